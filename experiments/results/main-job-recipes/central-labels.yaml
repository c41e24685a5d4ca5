# regression-1.yaml where an anchor holding several labels learns the central one (train.assignment).
base: regression-1.yaml
train:
  assignment: central
