# The main job's recipe of 2026-12-16 (configs/quick/ragt-3-3.yaml at 3f3e82d): the base of that day's variations.
base: ../../../configs/ragt-3-3.yaml
model:
  input_size: 128   # a 4x4 grid at stride 32
  init: zero_residual
  dropout: 0
train:
  batch_size: 8
  epochs: 30
  lambda_pos: 2
  lambda_neg: 1
  lambda_reg: 1
  assignment: central
  ema_decay: 0.998
  precision: bf16   # on a CPU without AVX512-BF16 the trainer says so and stays in fp32
  optimizer:
    lr: 3.0e-4
    clip_grad_norm: 10
  schedule:
    decay: cosine
    warmup_steps: 100
    final_ratio: 0.05
