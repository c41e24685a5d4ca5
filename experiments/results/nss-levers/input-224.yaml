# The main job's recipe at 224 px, a 7x7 grid (experiments/results/nss-levers/); its data and the fresh
# scenes prepared at 224 px from the same scenes
base: ../../../configs/quick/ragt-3-3.yaml
model:
  input_size: 224
