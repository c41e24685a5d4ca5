base: linear-zero.yaml
train:
  seed: 7
