# What every model shares: the paper's optimiser and schedule (docs/method.md §4) and NBMOD's anchor size.
model:
  anchor_w: 85.72   # mean label width at 416 on NBMOD's training split
  anchor_h: 19.15
  input_size: 416
  dropout: 0.1
train:
  epochs: 30
  seed: 42
  optimizer:
    lr: 1.0e-3
    beta1: 0.9
    beta2: 0.99     # the paper's text; PyTorch's default would be 0.999
    eps: 1.0e-8
    weight_decay: 0.01
