# The towel laid flat on the table (every corner visible unless clutter covers one).
defaults:
  - mixed
  - _self_
mode_weights: {flat: 1.0, drop: 0.0, hang_drop: 0.0, crumple: 0.0, fold: 0.0, targeted: 0.0}
