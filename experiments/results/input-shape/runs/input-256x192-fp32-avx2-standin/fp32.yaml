base: ../../../../../configs/quick/ragt-3-3.yaml
model:
  input_size: [256, 192]
train:
  precision: fp32
