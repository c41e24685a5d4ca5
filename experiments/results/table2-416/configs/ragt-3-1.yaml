base: ../../../../configs/ragt-3-1.yaml
model:
  input_size: 416
