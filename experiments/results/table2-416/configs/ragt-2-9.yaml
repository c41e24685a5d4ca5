base: ../../../../configs/ragt-2-9.yaml
model:
  input_size: 416
