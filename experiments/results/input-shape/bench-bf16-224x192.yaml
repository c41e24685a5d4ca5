base: ../../../configs/quick/ragt-3-3.yaml
model:
  input_size: [224, 192]
