# input-224.yaml with seed 1 (experiments/results/nss-levers/)
base: input-224.yaml
train:
  seed: 1
