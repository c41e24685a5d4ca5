# lr-6e-4.yaml with seed 7 (experiments/results/nss-levers/)
base: lr-6e-4.yaml
train:
  seed: 7
