# What every model shares: the paper's optimiser and schedule (docs/method.md §4) and NBMOD's anchor size.
model:
  anchor_w: 85.72   # mean label width at 416 on NBMOD's training split
  anchor_h: 19.15
  input_size: 416
  dropout: 0.1
  init: authors     # the authors' init_parameters (docs/method.md §6.8)
train:
  epochs: 30
  seed: 42
  epoch_views: all  # every image and its 7 transforms each epoch: the authors' offline 8x set
  optimizer:        # the authors' AdamW(lr=1e-3): torch's defaults (the paper's text prints beta2 0.99)
    lr: 1.0e-3
    beta1: 0.9
    beta2: 0.999
    eps: 1.0e-8
    weight_decay: 0.01
