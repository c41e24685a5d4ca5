# The main job's recipe in fp32 (what the trainer runs without AVX512-BF16), trained on five cluttered scenes
# for each plain one instead of three (README.md; the data: ragrasp synth --sss 867 --nss 4333, then prepare).
base: ../../../configs/quick/ragt-3-3.yaml
train:
  precision: fp32
