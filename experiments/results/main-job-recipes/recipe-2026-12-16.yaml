# The main job's recipe of 2026-12-16 (configs/quick/ragt-3-3.yaml at 3f3e82d): the base of that day's variations.
base: ../../../configs/ragt-3-3.yaml
# Set here as the paper configs' defaults were until 2026-12-19 (commit 6e0f016), so that these recipes run
# as they ran: one view of each image an epoch, beta2 0.99. Two changes of that commit are not options (no
# dropout between the transformer FFN's linear layers; PCA lighting's one standard deviation), so a rerun is a
# close draw of the recipe, not the recorded run to the digit.
model:
  input_size: 128   # a 4x4 grid at stride 32
  init: zero_residual
  dropout: 0
train:
  epoch_views: one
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
    beta2: 0.99
    clip_grad_norm: 10
  schedule:
    decay: cosine
    warmup_steps: 100
    final_ratio: 0.05
