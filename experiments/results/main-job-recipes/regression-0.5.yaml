# The main job's recipe with a five times heavier offset regression (lambda_reg 0.5 instead of 0.2).
base: recipe-2026-12-12.yaml
train:
  lambda_reg: 0.5
