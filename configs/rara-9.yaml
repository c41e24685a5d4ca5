# RARA-9: 9 rotation anchors, Table 1's batch size and loss weights.
base: base/rara.yaml
model:
  name: RARA-9
  anchors: 9
train:
  batch_size: 70
  lambda_pos: 2
  lambda_neg: 0.002
  lambda_reg: 10
