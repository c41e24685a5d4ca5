# ragt-3-4.yaml with seed 7 (experiments/sweep.sh)
base: ragt-3-4.yaml
train:
  seed: 7
