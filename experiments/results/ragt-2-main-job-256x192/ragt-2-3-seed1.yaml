# ragt-2-3.yaml, seed 1 (README.md)
base: ragt-2-3.yaml
train:
  seed: 1
