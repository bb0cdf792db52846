# Mixed lamps only: the lights of generator versions before lighting styles (same draws).
defaults:
  - random
  - _self_
style_weights: {sun: 0.0, soft: 0.0, lamps: 1.0}
