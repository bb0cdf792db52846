# DenseRegNet with a timm convnext_large encoder (paper-scale decoder). pretrained: true downloads
# timm's ImageNet weights (online); false trains from scratch.
_target_: training.models.build_dense_regnet
encoder: convnext_large
in_channels: 4
pretrained: true
separate_heads: true
predict_angle: true
pyramid_channels: 256
segmentation_channels: 128
dropout: 0.2
