# ragt-3-15.yaml with seed 42 (experiments/sweep.sh)
base: ragt-3-15.yaml
train:
  seed: 42
