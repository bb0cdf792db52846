# Only folds (once or twice), like the real dataset's folded configurations.
defaults:
  - mixed
  - _self_
mode_weights: {fold: 1.0}
