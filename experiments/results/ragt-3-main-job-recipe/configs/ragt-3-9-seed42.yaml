# ragt-3-9.yaml with seed 42 (experiments/sweep.sh)
base: ragt-3-9.yaml
train:
  seed: 42
