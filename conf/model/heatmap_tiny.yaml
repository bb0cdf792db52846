# Unit tests: timm's test ConvNeXt, random init, the heatmap method's code path.
_target_: training.models.build_keypoint_net
encoder: test_convnext
in_channels: 4
pretrained: false
heads: {heatmap: 1, angle: 2}
upsample: true   # +model.upsample_logits=true: the output convolution at stride 4, its logits upsampled (make compare)
pyramid_channels: 32
segmentation_channels: 32
dropout: 0.0
