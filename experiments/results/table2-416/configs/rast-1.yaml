base: ../../../../configs/rast-1.yaml
model:
  input_size: 416
