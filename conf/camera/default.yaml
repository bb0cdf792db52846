# 512x512 pinhole (45 deg vertical field of view), ~80 cm away, 70-90 deg elevation.
width: 512
height: 512
fx: 618.039
fy: 618.039
cx: null          # null = image centre (width - 1) / 2
cy: null
distance_range_m: [0.75, 0.85]
elevation_range_deg: [70.0, 90.0]
azimuth_range_deg: [0.0, 360.0]
target_jitter_m: 0.03
