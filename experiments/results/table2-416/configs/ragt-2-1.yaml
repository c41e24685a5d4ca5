base: ../../../../configs/ragt-2-1.yaml
model:
  input_size: 416
