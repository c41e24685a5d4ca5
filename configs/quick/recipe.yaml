# The main job's recipe for training from scratch in minutes on a CPU, measured on RAGT-3/3 and written for any
# of the twenty models: list it after a paper config, `base: [../rast-9.yaml, recipe.yaml]`. ragt-3-3.yaml
# beside it is the main job's (scripts/main_job.sh).
# The paper's recipe (configs/ragt-3-3.yaml: constant lr 1e-3, lambda 2 / 0.024 / 10) assumes an ImageNet
# backbone and ~10k steps. From scratch and for 1,188 steps (docs/recipes.md; the runs behind each choice are in
# experiments/results/main-job-recipes/):
# - every residual branch starts at zero (init: zero_residual), so the net leaves its constant-output start
#   within its first 500 steps; with PyTorch's initialisation that took 3 to 14 epochs, and bf16 runs none;
# - which makes bf16 autocast and no dropout usable from the first step: more steps in the time;
# - a warm-up and a cosine decay from 3e-4, clipped gradients, lambda_reg 1;
# - lambda_neg 10: the negatives that matter (a bin whose grasps an obstacle blocks, a distractor's cell) are
#   a few of the grid's 144 and their mean weighs them little against the ~3 positives;
# - an anchor holding several labels learns, at each step, the one its prediction is nearest to (any of them is
#   right for the metric), not the last in file order: less than half the offset loss;
# - the test scores and best.ckpt use a moving average of the weights;
# - the scenes at their own 4:3 shape, 256 x 192 (scale 0.4, no letterbox padding; grasps 11.8 px high
#   instead of 5.9 at 128 px), on the built-in data's 3 cluttered scenes for each plain one
#   (ragrasp/train/training_data.h): 90 % on unseen scenes where 192 x 192 gave 87 (experiments/results/input-shape/);
# - 2 epochs of 4,750 distinct scenes rather than 7 of 1,900: as accurate on unseen scenes in 0.71 of the
#   steps (experiments/results/more-scenes/);
# - the model predicts each image as the mean of its four flips (model.flip_average, four passes an image;
#   ragrasp's test-time augmentation, not the paper's): 0.6-1.8 points on scenes no run trained on, and the
#   trainer prints the one-pass figure beside it (experiments/results/flip-average-256x192/).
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
  precision: bf16   # on a CPU without AVX512-BF16 the trainer says so and stays in fp32
  epoch_views: one  # one view per image drawn online: 8x the epochs of the authors' 8 views in the same steps
  optimizer:
    lr: 3.0e-4
    beta2: 0.99     # as the recipe was measured
    clip_grad_norm: 10
  schedule:
    decay: cosine
    warmup_steps: 100
    final_ratio: 0.05
