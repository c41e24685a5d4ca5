# RAGT-3/1: 1 rotation anchor, Table 1's batch size and loss weights.
base: base/ragt-3.yaml
model:
  name: RAGT-3/1
  anchors: 1
train:
  batch_size: 75
  lambda_pos: 2
  lambda_neg: 0.04
  lambda_reg: 10
