# ragt-3-3-plain.yaml with seed 7 (experiments/sweep.sh)
base: ragt-3-3-plain.yaml
train:
  seed: 7
