# Only folds (once or twice), simgen v1's fold mode.
defaults:
  - mixed
  - _self_
mode_weights: {flat: 0.0, drop: 0.0, hang_drop: 0.0, crumple: 0.0, fold: 1.0, targeted: 0.0}
