# @package _global_
# CenterNet-style (Zhou et al. 2019): stride-4 heatmap + sub-pixel offset + focal loss, with a
# sin/cos angle head read at the peak cell. CPU scale by default (MobileNetV2, offline
# weights); paper scale: model=centernet_convnext_base.
defaults:
  - override /model: centernet_mobilenetv2
method:
  _target_: training.methods.CenterNetMethod
  sigma: 1.0               # Gaussian sigma in stride-4 cells
  predict_angle: true
localizer: null
loss:
  _target_: training.methods.CenterNetLoss
  heatmap_loss: focal     # or weighted_bce (the cloth-keypoints loss, positive_weight 10)
  offset_weight: 1.0
  angle_weight: 1.0
  predict_angle: ${method.predict_angle}
trainer:
  peak_threshold: 0.3
