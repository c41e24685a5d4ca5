# ragt-3-3.yaml with weighted labels (experiments/weighted_labels.sh)
base: ../../../../configs/ragt-3-3.yaml
model:
  name: RAGT-3/3 weighted
train:
  label_weights:
    enabled: true
    centre_zone: 0.5
    outer_weight: 0.6
