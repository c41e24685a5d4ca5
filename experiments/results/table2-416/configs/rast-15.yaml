base: ../../../../configs/rast-15.yaml
model:
  input_size: 416
