# ragt-3-1.yaml with seed 7 (experiments/sweep.sh)
base: ragt-3-1.yaml
train:
  seed: 7
