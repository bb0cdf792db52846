# Cloth-keypoint heatmaps at paper scale (Table IV: ConvNeXt-B); pretrained: true downloads
# timm's ImageNet weights (online).
_target_: training.models.build_keypoint_net
encoder: convnext_base
in_channels: 3
pretrained: true
heads: {heatmap: 1, angle: 2}
upsample: true   # +model.upsample_logits=true: the output convolution at stride 4, its logits upsampled (make compare)
pyramid_channels: 256
segmentation_channels: 128
dropout: 0.0
