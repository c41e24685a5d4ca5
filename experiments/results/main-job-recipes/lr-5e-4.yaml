# The main job's recipe from a higher peak rate (5e-4 instead of 3e-4).
base: recipe-2026-12-12.yaml
train:
  optimizer:
    lr: 5.0e-4
