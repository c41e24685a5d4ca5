base: ../../../../configs/ragt-3-3.yaml
model:
  input_size: 416
