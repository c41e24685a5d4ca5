base: ../../../../configs/ragt-2-3.yaml
model:
  input_size: 416
