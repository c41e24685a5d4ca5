# The main job's recipe, shortened for a two-fold run on a few dozen images: a warm-up that ends within the
# run, small batches, more epochs. A demonstration of the protocol, not a benchmark figure.
base: ../../../configs/quick/ragt-3-3.yaml
train:
  batch_size: 4
  epochs: 30
  schedule:
    warmup_steps: 10
