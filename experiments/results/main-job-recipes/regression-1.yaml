# zero-residual-bf16.yaml with a five times heavier offset regression (lambda_reg 1 instead of 0.2).
base: zero-residual-bf16.yaml
train:
  lambda_reg: 1
