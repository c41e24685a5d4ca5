# ragt-3-3-plain.yaml with seed 42 (experiments/sweep.sh)
base: ragt-3-3-plain.yaml
train:
  seed: 42
