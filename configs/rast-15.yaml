# RAST-15: 15 rotation anchors, Table 1's batch size and loss weights.
base: base/rast.yaml
model:
  name: RAST-15
  anchors: 15
train:
  batch_size: 75
  lambda_pos: 2
  lambda_neg: 0.0014
  lambda_reg: 10
