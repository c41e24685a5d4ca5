# The resolved config of this run: every key, as it trains.
model:
  name: RAGT-3/3 plain
  architecture: ragt3
  anchors: 3
  anchor_w: 39.14532532734607
  anchor_h: 8.814121211170347
  input_size: 192
  dropout: 0
  pretrained: ""
  init: zero_residual
  head:
    convset1_out: 120
    downsample1_hidden: 192
    downsample1_out: 128
    downsample2_hidden: 240
    downsample2_out: 160
    ffn_dim: 480
    width: 240
train:
  batch_size: 8
  epochs: 7
  lambda_pos: 2
  lambda_neg: 10
  lambda_reg: 1
  seed: 42
  ema_decay: 0.998
  precision: bf16
  fp32_epochs: 0
  progressive:
    input_size: 128
    epochs: 0
  assignment: nearest
  epoch_views: one
  sync_batchnorm: false
  optimizer:
    lr: 0.0003
    beta1: 0.9
    beta2: 0.99
    eps: 1e-08
    weight_decay: 0.01
    clip_grad_norm: 10
  schedule:
    decay: cosine
    warmup_steps: 100
    final_ratio: 0.05
  label_weights:
    enabled: false
    centre_zone: 0.5
    outer_weight: 0.6
