# The main job's recipe with twice its peak learning rate (experiments/results/nss-levers/)
base: ../../../configs/quick/ragt-3-3.yaml
train:
  optimizer:
    lr: 6.0e-4
