# ragt-3-3-weighted.yaml with seed 7 (experiments/sweep.sh)
base: ragt-3-3-weighted.yaml
train:
  seed: 7
