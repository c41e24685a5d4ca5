base: ../../../../configs/rara-3.yaml
model:
  input_size: 416
