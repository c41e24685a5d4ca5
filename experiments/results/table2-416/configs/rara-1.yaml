base: ../../../../configs/rara-1.yaml
model:
  input_size: 416
