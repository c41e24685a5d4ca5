# The main job's recipe (configs/quick/ragt-3-3.yaml, its lines below as they are) in fp32 on RAGT-2/3 instead of
# RAGT-3/3 (README.md, 2026-12-24). A copy rather than a base: RAGT-3's head widths are no keys of RAGT-2.
base: ../../../configs/ragt-2-3.yaml
model:
  input_size: [256, 192]   # width, height: an 8x6 grid at stride 32
  init: zero_residual
  dropout: 0
  flip_average: true  # at test time, in evaluate, detect, serve and export; validation runs one pass
train:
  batch_size: 8
  epochs: 2         # of the built-in data's training images (docs/data.md)
  lambda_pos: 2
  lambda_neg: 10
  lambda_reg: 1
  assignment: nearest
  ema_decay: 0.998
  precision: fp32   # what the trainer runs on a CPU without AVX512-BF16
  epoch_views: one  # one view per image drawn online: 8x the epochs of the authors' 8 views in the same steps
  optimizer:
    lr: 3.0e-4
    beta2: 0.99     # as the recipe was measured
    clip_grad_norm: 10
  schedule:
    decay: cosine
    warmup_steps: 100
    final_ratio: 0.05
