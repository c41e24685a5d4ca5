# RAGT-2/15: 15 rotation anchors, Table 1's batch size and loss weights.
base: base/ragt-2.yaml
model:
  name: RAGT-2/15
  anchors: 15
train:
  batch_size: 70
  lambda_pos: 2
  lambda_neg: 0.004
  lambda_reg: 10
