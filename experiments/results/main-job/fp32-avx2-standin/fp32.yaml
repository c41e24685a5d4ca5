# The main job's recipe in fp32: what the trainer runs on a CPU without AVX512-BF16 (README.md, 2026-12-22)
base: ../../../../configs/quick/ragt-3-3.yaml
train:
  precision: fp32
