# Intel RealSense D435 colour stream at 1280x720 (OV2740 sensor, nominally 69 x 42 deg).
# A factory calibration of one D435 reports fx = 918.61, fy = 915.97, ppx = 631.38,
# ppy = 356.67 at this resolution (librealsense issue #7300, rs-enumerate-devices -c);
# MuJoCo renders square pixels with a centred principal point, so fx = fy = 917.3 (their
# mean) and cx, cy = image centre: 69.8 x 42.9 deg. camera.short_side=256: 455x256.
defaults:
  - default
  - _self_
width: 1280
height: 720
fx: 917.3
fy: 917.3
cx: 639.5
cy: 359.5
