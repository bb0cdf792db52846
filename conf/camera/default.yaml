# A robot's camera: per-sample aspect ratio (1:1, 4:3 or 16:9, short side 512 px: 512x512,
# 683x512 or 910x512), horizontal field of view 55-90 deg, 0.5-1.6 m from the towel at
# 45-90 deg elevation with a small roll. The towel's width in the image is drawn (8-70 % of
# the frame width, log-uniform) and the distance follows (simgen.camera.draw_pose).
# A fixed sensor instead: conf/camera/{kinect_v2,realsense,zed2}.yaml; the original close
# square camera: conf/camera/close_square.yaml.
width: null             # null: drawn per sample; width, height and fx together fix the camera
height: null
fx: null
fy: null                # null = fx (MuJoCo renders square pixels)
cx: null                # null = image centre (width - 1) / 2, the only principal point MuJoCo renders
cy: null
short_side: null        # pixels of the short side; null = 512 for drawn frames, a fixed camera's own size
aspect_weights: {"1:1": 1.0, "4:3": 1.0, "16:9": 1.0}
aspect: null            # e.g. camera.aspect=16:9: every frame this aspect (overrides the weights)
hfov_range_deg: [55.0, 90.0]
distance_range_m: [0.5, 1.6]
towel_width_fraction_range: [0.08, 0.70]   # null: distance uniform in distance_range_m instead
elevation_range_deg: [45.0, 90.0]
azimuth_range_deg: [0.0, 360.0]
roll_range_deg: [-8.0, 8.0]
target_jitter_m: 0.03
