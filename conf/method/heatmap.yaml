# @package _global_
# Cloth keypoints (Lips et al. 2024): KeypointNet with full-resolution Gaussian heatmaps and a
# sin/cos angle head, positive-weighted BCE, the repository's peak detection. CPU scale by
# default (MobileNetV2, offline weights); paper scale: model=heatmap_convnext_base.
defaults:
  - override /model: heatmap_mobilenetv2
method:
  _target_: training.methods.HeatmapMethod
  sigma: 2.0               # Gaussian sigma in input pixels (256 px inputs; 4 at 512-768)
  angle_radius: 4.0        # the angle head is trained within this many pixels of a corner
  predict_angle: true
  centre_on_pixel: false   # Gaussians centred on each corner's integer pixel (for loss.heatmap_loss=focal)
localizer: null
loss:
  _target_: training.methods.HeatmapLoss
  heatmap_loss: weighted_bce  # or focal (CenterNet's; set method.centre_on_pixel=true)
  positive_weight: 10.0
  angle_weight: 1.0
  predict_angle: ${method.predict_angle}
trainer:
  peak_threshold: 0.3      # sigmoid heatmap score of a detection
