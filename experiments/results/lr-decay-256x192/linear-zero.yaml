# The main job's fp32 recipe with the learning rate falling in a straight line to zero after the warm-up,
# instead of along half a cosine to 0.05 of the peak (README.md, 2026-12-24)
base: ../main-job/fp32-avx2-standin/fp32.yaml
train:
  schedule:
    decay: linear
    final_ratio: 0
