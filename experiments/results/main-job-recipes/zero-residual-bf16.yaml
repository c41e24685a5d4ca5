# The recipe of 2026-12-15 with every residual branch starting at zero, in bf16 from the first step, no dropout.
base: recipe-2026-12-15.yaml
model:
  init: zero_residual
  dropout: 0
train:
  precision: bf16
  fp32_epochs: 0
