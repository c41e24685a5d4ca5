# three-epochs.yaml with seed 7 (experiments/results/more-scenes/)
base: three-epochs.yaml
train:
  seed: 7
