# Unit tests: MobileNetV2 at width 0.25, random init, the Faster R-CNN method's code path.
_target_: training.models.build_faster_rcnn
backbone: tiny
in_channels: 3
pretrained: false
box_size: 12
min_size: ${data.size}
max_size: 4096
detections_per_image: 50
