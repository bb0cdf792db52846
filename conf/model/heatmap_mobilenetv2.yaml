# Cloth-keypoint heatmaps at CPU scale: MobileNetV2 encoder with the offline ImageNet weights.
_target_: training.models.build_keypoint_net
encoder: mobilenetv2_100
in_channels: 4
pretrained: offline
heads: {heatmap: 1, angle: 2}
upsample: true   # +model.upsample_logits=true: the output convolution at stride 4, its logits upsampled (make compare)
pyramid_channels: 128
segmentation_channels: 64
dropout: 0.0
