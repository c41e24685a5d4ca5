# RAST-3: 3 rotation anchors, Table 1's batch size and loss weights.
base: base/rast.yaml
model:
  name: RAST-3
  anchors: 3
train:
  batch_size: 70
  lambda_pos: 2
  lambda_neg: 0.003
  lambda_reg: 10
