# ragt-3-3.yaml with seed 42 (experiments/sweep.sh)
base: ragt-3-3.yaml
train:
  seed: 42
