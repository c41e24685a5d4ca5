# RAGT-3/4: 4 rotation anchors, Table 1's batch size and loss weights.
base: base/ragt-3.yaml
model:
  name: RAGT-3/4
  anchors: 4
train:
  batch_size: 80
  lambda_pos: 2
  lambda_neg: 0.02
  lambda_reg: 10
