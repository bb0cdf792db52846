# simgen v2 default: every sample aims at one of the ten ViCoS corner configurations
# (uniform, as the real dataset was captured), reached by a recipe of manipulation
# primitives from a towel spread out by hand; a miss is re-planned up to max_class_retries
# times. Override target_classes to aim elsewhere, e.g. folded only:
#   'crumple.target_classes={4_table: 0, ..., fold_1x: 1.0, fold_2x: 1.0}' (list every class)
defaults:
  - mixed
  - _self_
mode_weights: {flat: 0.0, drop: 0.0, hang_drop: 0.0, crumple: 0.0, fold: 0.0, targeted: 1.0}
