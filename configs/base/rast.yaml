# RAST: stride-16 trunk, two Semi Transformer Blocks (docs/method.md §6).
base: train.yaml
model:
  architecture: rast
  head:
    ffn_dim: 432
