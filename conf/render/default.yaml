# Off-screen rendering and optional sensor effects (applied to images only, never to labels).
shadow_size: 1024
shadow_clip: 1.0                  # MuJoCo's map/shadowclip for directional lights; smaller is sharper but shows acne rings under grazing light
multisamples: 4
depth_noise: none                 # none | kinect_v2
min_towel_pixels: 400
visibility_depth_tolerance_m: 0.005   # between the corner's own surface (-3 mm) and a layer on it (-9 mm)
visibility_pixel_radius: 2
effects:
  probability: 0.0                # chance that a sample gets camera effects at all
  noise_sigma_range: [0.0, 6.0]
  blur_probability: 0.3
  blur_sigma_range: [0.3, 1.2]
  exposure_range: [0.8, 1.25]
  jpeg_probability: 0.3
  jpeg_quality_range: [40, 90]
