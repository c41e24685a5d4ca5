# ranking.yaml with seed 7 (experiments/results/nss-levers/)
base: ranking.yaml
train:
  seed: 7
