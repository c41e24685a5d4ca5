# RAGT-2/9: 9 rotation anchors, Table 1's batch size and loss weights.
base: base/ragt-2.yaml
model:
  name: RAGT-2/9
  anchors: 9
train:
  batch_size: 75
  lambda_pos: 2
  lambda_neg: 0.01
  lambda_reg: 10
