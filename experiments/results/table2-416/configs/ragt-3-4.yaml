base: ../../../../configs/ragt-3-4.yaml
model:
  input_size: 416
