# RAGT-3/9: 9 rotation anchors, Table 1's batch size and loss weights.
base: base/ragt-3.yaml
model:
  name: RAGT-3/9
  anchors: 9
train:
  batch_size: 80
  lambda_pos: 2
  lambda_neg: 0.008
  lambda_reg: 10
