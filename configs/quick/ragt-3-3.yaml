# RAGT-3/3 trained from scratch in minutes on a CPU: the main job's recipe (scripts/main_job.sh).
# The paper's recipe (configs/ragt-3-3.yaml: constant lr 1e-3, lambda 2 / 0.024 / 10) assumes an ImageNet
# backbone and ~10k steps. From scratch and for ~2k steps on this CPU it does not learn: at lr 1e-3 the
# network gives every image the same output, and with lambda_reg 10 the regression of the offsets drowns
# the confidence, which then never ranks the fruit's cell first. What learns instead, measured on the
# built-in synthetic scenes (README, "The main job"):
# a warm-up and a cosine decay from 3e-4, clipped gradients, and a confidence-first loss weighting; the test
# scores and best.ckpt use a moving average of the weights (it leaves the training itself unchanged). After the
# take-off the forward pass runs under bf16 autocast, which keeps the whole job under 30 minutes on the README's CPU.
base: ../ragt-3-3.yaml
model:
  input_size: 128   # a 4x4 grid at stride 32
train:
  batch_size: 8
  epochs: 25
  lambda_pos: 2
  lambda_neg: 1
  lambda_reg: 0.2
  ema_decay: 0.998
  precision: bf16   # on a CPU without AVX512-BF16 the trainer says so and stays in fp32
  fp32_epochs: 4    # the take-off (epoch 3) in fp32, the rest 1.2x faster
  optimizer:
    lr: 3.0e-4
    clip_grad_norm: 10
  schedule:
    decay: cosine
    warmup_steps: 100
    final_ratio: 0.05
