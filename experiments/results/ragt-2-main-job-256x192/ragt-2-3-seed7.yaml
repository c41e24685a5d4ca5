# ragt-2-3.yaml, seed 7 (README.md)
base: ragt-2-3.yaml
train:
  seed: 7
