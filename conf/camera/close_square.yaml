# The original camera (generator versions before the robot camera): 512x512, fx = fy =
# 618.04 (45 deg field of view), 75-85 cm from the towel at 70-90 deg elevation, no roll,
# so the towel fills most of the frame. Draws the same poses as those versions did.
defaults:
  - default
  - _self_
width: 512
height: 512
fx: 618.039
fy: 618.039
distance_range_m: [0.75, 0.85]
towel_width_fraction_range: null
elevation_range_deg: [70.0, 90.0]
roll_range_deg: [0.0, 0.0]
