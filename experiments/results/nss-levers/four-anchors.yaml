# The main job's recipe with 4 rotation anchors: RAGT-3/4 (experiments/results/nss-levers/)
base: ../../../configs/quick/ragt-3-3.yaml
model:
  name: RAGT-3/4
  anchors: 4
