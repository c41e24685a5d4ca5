base: no-quarter-turns.yaml
train:
  seed: 7
