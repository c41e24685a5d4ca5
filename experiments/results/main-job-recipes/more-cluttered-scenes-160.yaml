# more-cluttered-scenes.yaml at 160 px (a 5x5 grid): 10 epochs of 2,000 images, about the compute of 15 at 128 px.
base: more-cluttered-scenes.yaml
model:
  input_size: 160
train:
  epochs: 10
