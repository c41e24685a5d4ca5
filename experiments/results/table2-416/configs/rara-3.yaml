base: /work/main/configs/rara-3.yaml
model:
  input_size: 416
