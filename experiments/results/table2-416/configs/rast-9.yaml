base: ../../../../configs/rast-9.yaml
model:
  input_size: 416
