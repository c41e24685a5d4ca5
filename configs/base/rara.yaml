# RARA: stride-16 trunk with region attention and ResSPPF; widths chosen to meet Table 2 (see WIDTHS.md).
base: train.yaml
model:
  architecture: rara
  head:
    attention_hidden: 352
    sppf_pooled: 288
    sppf_fuse_kernel: 3
