base: ../../../../configs/ragt-2-4.yaml
model:
  input_size: 416
