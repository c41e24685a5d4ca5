# RAGT-3: the authors' published widths (docs/method.md §6).
base: train.yaml
model:
  architecture: ragt3
  head:
    downsample1_hidden: 192
    downsample1_out: 128
    convset1_out: 120
    downsample2_hidden: 240
    downsample2_out: 160
    width: 240
    ffn_dim: 480
