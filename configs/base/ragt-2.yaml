# RAGT-2: RAGT-3 without the stride-8 path. The paper's text keeps RAGT-3's transformer (d 240, ffn 480); the
# second downsample conv's widths are chosen to meet Table 2 (see WIDTHS.md).
base: train.yaml
model:
  architecture: ragt2
  head:
    downsample2_hidden: 304
    downsample2_out: 256
    width: 240
    ffn_dim: 480
