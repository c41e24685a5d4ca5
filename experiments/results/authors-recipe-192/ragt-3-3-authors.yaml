base: ../../../configs/ragt-3-3.yaml
model:
  name: RAGT-3/3 authors
train:
  epoch_views: one
