# The main job's recipe of 2026-12-16 (negatives-10.yaml, as configs/quick/ragt-3-3.yaml had it) with the
# nearest assignment: an anchor holding several labels learns, at each step, the one its prediction is
# closest to, instead of the central one.
base: negatives-10.yaml
train:
  assignment: nearest
