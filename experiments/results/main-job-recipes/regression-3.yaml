# zero-residual-bf16.yaml with lambda_reg 3.
base: zero-residual-bf16.yaml
train:
  lambda_reg: 3
