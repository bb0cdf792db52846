# Training-free localizer: each pixel votes for the points its direction vector hits within
# voting_radius pixels. Heatmap is at most 1 (a perfect sink); see docs/model.md for thresholds.
_target_: training.localization.build_localizer
kind: voting
checkpoint: null
voting_radius: 12
