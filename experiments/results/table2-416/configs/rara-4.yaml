base: ../../../../configs/rara-4.yaml
model:
  input_size: 416
