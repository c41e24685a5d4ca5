base: ../../../../configs/rara-9.yaml
model:
  input_size: 416
