# The main job's recipe at a 256 x 256 square (an 8x8 grid): the scale of 256x192 (0.4) with the padding of a
# square, 1.78x the pixels of 192 px (experiments/results/input-shape/); seed 42
base: ../../../configs/quick/ragt-3-3.yaml
model:
  input_size: 256
