base: ../../../../configs/ragt-3-9.yaml
model:
  input_size: 416
