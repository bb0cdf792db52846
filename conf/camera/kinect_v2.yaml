# Kinect V2 colour camera as in the ViCoS Towel Dataset: 1920x1080, fx = fy = 1081.372,
# cx = 959.5, cy = 539.5 (83.2 x 53.1 deg field of view), with the default robot-camera
# pose distribution. camera.short_side=256 renders the same field of view at 455x256
# (fx = 256.33), e.g. for CPU-sized datasets.
defaults:
  - default
  - _self_
width: 1920
height: 1080
fx: 1081.372
fy: 1081.372
cx: 959.5
cy: 539.5
