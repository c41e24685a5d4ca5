# The main job's recipe with seed 7 (experiments/results/more-scenes/)
base: ../../../configs/quick/ragt-3-3.yaml
train:
  seed: 7
