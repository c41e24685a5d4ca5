# ragt-3-9.yaml with seed 7 (experiments/sweep.sh)
base: ragt-3-9.yaml
train:
  seed: 7
