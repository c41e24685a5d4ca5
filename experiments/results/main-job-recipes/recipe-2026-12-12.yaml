# The main job's recipe of 2026-12-12 to 2026-12-14 (configs/quick/ragt-3-3.yaml then), kept so that the
# variations of those days still run as they did.
base: ../../../configs/ragt-3-3.yaml
model:
  input_size: 128   # a 4x4 grid at stride 32
train:
  batch_size: 8
  epochs: 25
  lambda_pos: 2
  lambda_neg: 1
  lambda_reg: 0.2
  optimizer:
    lr: 3.0e-4
    clip_grad_norm: 10
  schedule:
    decay: cosine
    warmup_steps: 100
    final_ratio: 0.05
