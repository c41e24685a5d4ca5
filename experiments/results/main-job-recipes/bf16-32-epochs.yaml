# The main job's recipe under bf16 autocast and without dropout (1.4x the training speed on the README's CPU),
# for 32 epochs in about the main job's time. The seeds of the table in README.md were set with train.seed.
base: recipe-2026-12-12.yaml
model:
  dropout: 0
train:
  epochs: 32
  precision: bf16
