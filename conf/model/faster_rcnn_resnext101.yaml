# Faster R-CNN at paper scale (Table IV: ResNeXt-101 32x8d FPN); pretrained: true downloads
# torchvision's ImageNet weights (online). box_size: 3 x the 20 px tolerance at 768 px.
_target_: training.models.build_faster_rcnn
backbone: resnext101_32x8d
in_channels: 3
pretrained: true
box_size: 60
min_size: ${data.size}
max_size: 4096
detections_per_image: 100
