# ragt-3-3-weighted.yaml with seed 42 (experiments/sweep.sh)
base: ragt-3-3-weighted.yaml
train:
  seed: 42
