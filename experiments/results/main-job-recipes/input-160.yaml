# The main job's recipe at 160 px (a 5x5 grid instead of 4x4), 16 epochs: about the same compute as 25 at 128.
base: recipe-2026-12-12.yaml
model:
  input_size: 160
train:
  epochs: 16
