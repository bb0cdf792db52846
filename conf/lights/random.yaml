# 1-3 lights, directional or spot, colour temperature 2000-6500 K, with shadows.
count_range: [1, 3]
spot_probability: 0.3
kelvin_range: [2000.0, 6500.0]
height_m: 1.0
zenith_max_deg: 55.0
diffuse_range: [0.4, 0.8]
ambient_range: [0.05, 0.25]
headlight_range: [0.0, 0.2]
shadows: true
spot_cutoff_range_deg: [25.0, 50.0]
