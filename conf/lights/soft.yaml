# Soft overhead light only: several weak lights near the zenith, high ambient, faint shadows.
defaults:
  - random
  - _self_
style_weights: {sun: 0.0, soft: 1.0, lamps: 0.0}
