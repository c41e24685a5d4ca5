# The main job's recipe in fp32 (../fp32-avx2-standin/fp32.yaml, configs/quick/ragt-3-3.yaml at 256 x 192), seed 1:
# a second and third draw of what a CPU without AVX512-BF16 trains (README.md, 2026-12-23)
base: ../fp32-avx2-standin/fp32.yaml
train:
  seed: 1
