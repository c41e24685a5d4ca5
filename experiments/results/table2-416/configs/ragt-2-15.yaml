base: ../../../../configs/ragt-2-15.yaml
model:
  input_size: 416
