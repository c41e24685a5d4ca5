# The recipe on 500 SSS + 1,500 NSS training scenes (ragrasp synth --sss 600 --nss 1600, 100 of each held out):
# 15 epochs of 2,000 images, the steps of 30 epochs of 1,000.
base: recipe-2026-12-16.yaml
train:
  epochs: 15
