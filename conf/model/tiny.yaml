# Unit tests: timm's 0.2 M-parameter test ConvNeXt, random init, same code path as the paper model.
_target_: training.models.build_dense_regnet
encoder: test_convnext
in_channels: 4
pretrained: false
separate_heads: true
predict_angle: true
pyramid_channels: 32
segmentation_channels: 32
dropout: 0.0
