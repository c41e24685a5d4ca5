base: ../../../../configs/rast-2.yaml
model:
  input_size: 416
