# ragt-3-3.yaml with plain labels (experiments/weighted_labels.sh)
base: ../../../../configs/ragt-3-3.yaml
model:
  name: RAGT-3/3 plain
