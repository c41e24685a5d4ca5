# RAGT-3/3: 3 rotation anchors, Table 1's batch size and loss weights.
base: base/ragt-3.yaml
model:
  name: RAGT-3/3
  anchors: 3
train:
  batch_size: 80
  lambda_pos: 2
  lambda_neg: 0.024
  lambda_reg: 10
