# RAGT-2/1: 1 rotation anchor, Table 1's batch size and loss weights.
base: base/ragt-2.yaml
model:
  name: RAGT-2/1
  anchors: 1
train:
  batch_size: 80
  lambda_pos: 2
  lambda_neg: 0.04
  lambda_reg: 10
