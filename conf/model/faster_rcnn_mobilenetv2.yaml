# Faster R-CNN at CPU scale: torchvision MobileNetV2 to stride 16 with the offline ImageNet
# weights (frozen BatchNorm). box_size: 3 x the 20 px tolerance at 768 px, scaled to 256 px.
_target_: training.models.build_faster_rcnn
backbone: mobilenetv2
in_channels: 3
pretrained: offline
box_size: 20
min_size: ${data.size}
max_size: 4096
detections_per_image: 100
