# The towel laid flat on the table (every corner visible unless clutter covers one).
defaults:
  - mixed
  - _self_
mode_weights: {flat: 1.0}
