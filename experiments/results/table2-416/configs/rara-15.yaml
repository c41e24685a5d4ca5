base: ../../../../configs/rara-15.yaml
model:
  input_size: 416
