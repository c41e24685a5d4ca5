# more-cluttered-scenes-160.yaml with λ_neg 4: a blocked bin or a distractor's cell, a negative the net must
# learn, weighs λ_neg / ~72 negatives of an image against λ_pos / ~3 positives.
base: more-cluttered-scenes-160.yaml
train:
  lambda_neg: 4
