# The main job (configs/quick/ragt-3-3.yaml) with seed 1: the plain arm's third seed (experiments/results/nss-levers/)
base: ../../../configs/quick/ragt-3-3.yaml
train:
  seed: 1
