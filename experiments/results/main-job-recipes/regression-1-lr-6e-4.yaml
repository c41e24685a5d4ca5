# regression-1.yaml from twice the peak rate (6e-4).
base: regression-1.yaml
train:
  optimizer:
    lr: 6.0e-4
