# nearest-labels.yaml at 192 px (a 6x6 grid; grasps 8.8 px high instead of 7.4), over 7 epochs instead of 10:
# 1.44x the time per image, so about the same time in all.
base: nearest-labels.yaml
model:
  input_size: 192
train:
  epochs: 7
