# The recipe of 2026-12-15 with every residual branch starting at zero, all in fp32 (dropout 0.1).
base: recipe-2026-12-15.yaml
model:
  init: zero_residual
train:
  precision: fp32
  fp32_epochs: 0
