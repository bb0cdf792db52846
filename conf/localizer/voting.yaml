# Training-free localizer: each pixel votes for the points its direction vector hits within
# voting_radius pixels. Heatmap is at most 1 (a perfect sink); see docs/model.md for thresholds.
_target_: training.localization.build_localizer
kind: voting
checkpoint: null
voting_radius: 12
# The distance gate, as in locnet.yaml (0 = off)
distance_gate: 0.0
gate_free_px: 2.0
gate_window: 9
# Direction vectors rescaled to length 1 first, as in locnet.yaml (false = as predicted)
unit_directions: false
