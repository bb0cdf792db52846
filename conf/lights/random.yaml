# One lighting style per sample, equally often: a hard sun (one strong directional light,
# low ambient, deep sharp shadows), soft overhead light (3-5 weaker lights near the zenith,
# high ambient, faint shadows) or mixed lamps (1-3 directional or spot lights of 2000-6500 K).
# Single styles: lights=sun, lights=soft, lights=lamps (the lights before styles existed).
style_weights: {sun: 1.0, soft: 1.0, lamps: 1.0}
height_m: 1.0                       # lights 1 m above the table (as in the paper), aimed at the towel
shadows: true
lamps:
  count_range: [1, 3]
  spot_probability: 0.3
  kelvin_range: [2000.0, 6500.0]
  zenith_max_deg: 55.0
  diffuse_range: [0.4, 0.8]         # the first lamp; the others 0.3-0.6 of it
  ambient_range: [0.05, 0.25]
  headlight_range: [0.0, 0.2]
  spot_cutoff_range_deg: [25.0, 50.0]
sun:
  zenith_range_deg: [15.0, 60.0]
  kelvin_range: [4800.0, 6500.0]
  diffuse_range: [0.85, 1.15]
  ambient_range: [0.02, 0.08]       # total ambient
  headlight_range: [0.0, 0.05]
  sky_range: [0.05, 0.20]           # a shadowless bluish fill from overhead (the sky)
  sky_kelvin: 9000.0
soft:
  count_range: [3, 5]
  zenith_max_deg: 30.0
  kelvin_range: [3500.0, 6500.0]
  diffuse_total_range: [0.40, 0.65] # shared out among the lights
  ambient_range: [0.22, 0.35]       # total ambient, all lights together
  headlight_range: [0.03, 0.10]
  shadow_count: 2                   # the strongest ones cast shadows (each costs a render pass)
