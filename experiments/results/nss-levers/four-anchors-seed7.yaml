# four-anchors.yaml with seed 7 (experiments/results/nss-levers/)
base: four-anchors.yaml
train:
  seed: 7
