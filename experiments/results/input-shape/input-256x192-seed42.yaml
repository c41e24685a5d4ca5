# The main job's recipe (configs/quick/ragt-3-3.yaml) at a 256 x 192 input, an 8x6 grid: the 640 x 480 scenes
# fill it without padding (experiments/results/input-shape/); seed 42. Its data: the built-in scenes prepared
# again at 256x192 (`ragrasp prepare RAW OUT --input-size 256x192 --test-per-subset 100`, the same split)
base: ../../../configs/quick/ragt-3-3.yaml
model:
  input_size: [256, 192]
train:
  seed: 42
