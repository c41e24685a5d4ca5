# RAGT-3/3 trained from scratch in minutes on a CPU: the main job's recipe (scripts/main_job.sh).
# The paper's recipe (configs/ragt-3-3.yaml: constant lr 1e-3, lambda 2 / 0.024 / 10) assumes an ImageNet
# backbone and ~10k steps. From scratch and for 2,500 steps on this CPU (README, "The main job's recipe";
# experiments/results/main-job-recipes/):
# - every residual branch starts at zero (init: zero_residual), so the net leaves its constant-output start
#   within the first two epochs; with PyTorch's initialisation that took 3 to 14 epochs, and bf16 runs none;
# - which makes bf16 autocast and no dropout usable from the first step: 1.4x the steps of fp32 with dropout;
# - a warm-up and a cosine decay from 3e-4, clipped gradients, lambda_reg 1;
# - lambda_neg 10: the negatives that matter (a bin whose grasps an obstacle blocks, a distractor's cell) are
#   a few of the grid's 72 and their mean weighs them little against the ~3 positives;
# - an anchor holding several labels learns the central one, not the last in file order: half the offset loss;
# - the test scores and best.ckpt use a moving average of the weights;
# - 160 px rather than 128 (grasps 7.4 px high instead of 5.9), on the built-in data's 3 cluttered scenes
#   for each plain one (ragrasp/training_data.h): 1.5x the time per image, better boxes at strict thresholds.
base: ../ragt-3-3.yaml
model:
  input_size: 160   # a 5x5 grid at stride 32
  init: zero_residual
  dropout: 0
train:
  batch_size: 8
  epochs: 10        # of 2,000 images (500 SSS + 1,500 NSS)
  lambda_pos: 2
  lambda_neg: 10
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
