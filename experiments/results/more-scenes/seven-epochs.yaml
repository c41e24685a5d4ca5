# The main job's recipe until 2026-12-21: 7 epochs, on 600 SSS + 1,600 NSS scenes (experiments/results/more-scenes/)
base: ../../../configs/quick/ragt-3-3.yaml
train:
  epochs: 7
