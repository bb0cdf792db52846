# Hard light only: one strong directional sun with deep sharp shadows (the "hard light" shift set).
defaults:
  - random
  - _self_
style_weights: {sun: 1.0, soft: 0.0, lamps: 0.0}
