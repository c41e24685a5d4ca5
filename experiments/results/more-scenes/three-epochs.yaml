# The main job's recipe with 3 epochs (experiments/results/more-scenes/)
base: ../../../configs/quick/ragt-3-3.yaml
train:
  epochs: 3
