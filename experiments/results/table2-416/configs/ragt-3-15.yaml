base: ../../../../configs/ragt-3-15.yaml
model:
  input_size: 416
