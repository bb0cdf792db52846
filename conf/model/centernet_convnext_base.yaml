# CenterNet at paper scale: the ConvNeXt-B encoder of the heatmap row (REFERENCE.md does not name
# the Table IV CenterNet backbone); pretrained: true downloads timm's ImageNet weights (online).
_target_: training.models.build_keypoint_net
encoder: convnext_base
in_channels: 3
pretrained: true
heads: {heatmap: 1, offset: 2, angle: 2}
upsample: false
pyramid_channels: 256
segmentation_channels: 128
dropout: 0.0
