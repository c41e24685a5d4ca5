# The main job's recipe with progressive resizing: 8 epochs, the first 4 at 128 px.
base: ../../../configs/quick/ragt-3-3.yaml
train:
  epochs: 8
  progressive:
    input_size: 128
    epochs: 4
