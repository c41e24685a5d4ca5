base: ../../fp32-avx2-standin/fp32.yaml
train:
  seed: 1
