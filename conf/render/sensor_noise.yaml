# Camera effects on half of the samples and a Kinect-V2-like depth model.
defaults:
  - default
  - _self_
depth_noise: kinect_v2
effects:
  probability: 0.5
