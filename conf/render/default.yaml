# Off-screen rendering and sensor effects (applied to images only, never to labels).
shadow_size: 1024                 # texels per metre of the map's half-width when fitted (a 2.5 m map gets 2560)
# Shadow maps: near their edge MuJoCo's maps give acne fields and stray shadows, so the
# directional map is fitted to each view (the ground seen in the image reaches 0.7 of its
# half-width) and the spot frustum reaches past the lit cone (acne statistic in
# tests/simgen/test_render.py; trial in docs/simgen.md).
shadow_clip: null                 # map/shadowclip, half-width (m) around the towel; null: fitted per view
shadow_clip_range: [0.5, 2.5]     # bounds of the fit: texels of 1-5 mm at shadow_size 1024
shadow_scale: null                # map/shadowscale: spot frustum = 2 x cutoff x this; null: fitted per view
shadow_scale_range: [0.3, 1.5]    # bounds of the fit (past ~1.4 the frustum edge is outside the lit cone)
multisamples: 4
depth_noise: none                 # none | kinect_v2
min_towel_pixels: 400             # at 512x512, scaled with the image area; fewer -> no_towel_in_view
visibility_depth_tolerance_m: 0.005   # between the corner's own surface (-3 mm) and a layer on it (-9 mm)
visibility_pixel_radius: 2
stacked_corner_separation: 0.03   # visible corners closer than this x short side: the nearest to the camera keeps the label
effects:
  exposure_probability: 0.8       # auto-exposure error: gain on linear intensity
  exposure_range: [0.7, 1.4]
  white_balance_probability: 0.6  # auto-white-balance error: per-channel gains on linear intensity
  white_balance_shift_range: [-0.12, 0.12]   # log gain, + red / - blue (amber-blue)
  white_balance_tint_range: [-0.04, 0.04]    # log gain of green (green-magenta)
  probability: 0.0                # chance that a sample gets noise, blur and JPEG
  noise_sigma_range: [0.0, 6.0]
  blur_probability: 0.3
  blur_sigma_range: [0.3, 1.2]
  jpeg_probability: 0.3
  jpeg_quality_range: [40, 90]
