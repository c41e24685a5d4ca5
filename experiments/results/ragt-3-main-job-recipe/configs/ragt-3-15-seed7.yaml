# ragt-3-15.yaml with seed 7 (experiments/sweep.sh)
base: ragt-3-15.yaml
train:
  seed: 7
