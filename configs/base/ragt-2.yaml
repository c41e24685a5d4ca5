# RAGT-2: RAGT-3 without the stride-8 path; widths chosen to meet Table 2 (see WIDTHS.md).
base: train.yaml
model:
  architecture: ragt2
  head:
    downsample2_hidden: 256
    downsample2_out: 160
    width: 304
    ffn_dim: 608
