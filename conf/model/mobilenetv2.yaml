# CPU default: MobileNetV2 encoder with torchvision's offline ImageNet weights
# (towelgrasp-fetch-weights; make setup runs it), lighter decoder.
_target_: training.models.build_dense_regnet
encoder: mobilenetv2_100
in_channels: 4
pretrained: offline
separate_heads: true
predict_angle: true
# Half the widths of 128/64 (until 25 Dec): a CPU training step of 4 RGB-D 256x256 crops takes
# 302-310 ms against 431-476 ms (2 threads), and in make compare's protocol (RGB, 5 minutes,
# fp32) CeDiRNet trained 754 and 731 steps instead of 521 and 528 and scored F1@20 51.4 and
# 51.0 against 48.4 and 48.3 (seeds 0, 1; docs/model.md, "Decoder width"). 32/16 is only 8 %
# faster again.
pyramid_channels: 64
segmentation_channels: 32
dropout: 0.2
