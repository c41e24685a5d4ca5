# The main job's recipe with twice its weight on the negative anchors (README.md).
base: ../../../configs/quick/ragt-3-3.yaml
train:
  lambda_neg: 20
