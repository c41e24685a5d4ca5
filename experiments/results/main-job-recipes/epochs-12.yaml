# The main job's recipe of 2026-12-16 (negatives-10.yaml) over 12 epochs instead of 10: the cosine stretched
# over the time the 30 minutes leave.
base: negatives-10.yaml
train:
  epochs: 12
