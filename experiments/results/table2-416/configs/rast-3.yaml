base: ../../../../configs/rast-3.yaml
model:
  input_size: 416
