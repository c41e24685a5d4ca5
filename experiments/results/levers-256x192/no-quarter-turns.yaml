# The main job's recipe without the quarter turns, which at 256 x 192 letterbox the scene to 0.75 of its size
# (README.md): the image as it is and five transforms, each drawn with probability 1/6.
base: ../../../configs/quick/ragt-3-3.yaml
train:
  transforms: [rot180, hflip, vflip, pca, noise]
