# The main job's recipe (configs/quick/recipe.yaml) in fp32 on RAGT-2/3 instead of RAGT-3/3 (README.md, 2026-12-24)
base: [../../../configs/ragt-2-3.yaml, ../../../configs/quick/recipe.yaml]
train:
  precision: fp32   # what the trainer runs on a CPU without AVX512-BF16
