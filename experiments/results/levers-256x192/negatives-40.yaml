# The main job's recipe with four times its weight on the negative anchors (README.md).
base: ../../../configs/quick/ragt-3-3.yaml
train:
  lambda_neg: 40
