# @package _global_
# Faster R-CNN (torchvision) on fixed-size boxes centred on each corner; a box centre is a
# predicted corner; no approach angles (docs/baselines.md). RGB only. CPU scale by default
# (MobileNetV2, offline weights, 20 px boxes at 256 px); paper scale:
# model=faster_rcnn_resnext101 (60 px boxes at 768 px).
defaults:
  - override /model: faster_rcnn_mobilenetv2
method:
  _target_: training.methods.FasterRCNNMethod
  box_size: ${model.box_size}
localizer: null
loss:
  _target_: training.methods.DetectorLoss
data:
  channels: rgb
trainer:
  peak_threshold: 0.5      # detection score of a box
