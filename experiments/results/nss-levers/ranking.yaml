# The main job's recipe with the ranking term (experiments/results/nss-levers/)
base: ../../../configs/quick/ragt-3-3.yaml
train:
  lambda_rank: 1
