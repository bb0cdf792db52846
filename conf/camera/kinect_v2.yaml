# Kinect V2 colour camera as in the ViCoS Towel Dataset: 1920x1080, fx = 1081.372.
defaults:
  - default
  - _self_
width: 1920
height: 1080
fx: 1081.372
fy: 1081.372
cx: 959.5
cy: 539.5
