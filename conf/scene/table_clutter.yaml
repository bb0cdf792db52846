# A table with household clutter on it and on the towel (half of the samples, as in the real dataset).
table_half_size_m: [0.75, 0.75]
table_thickness_m: 0.03
table_friction_range: [0.5, 1.0]
clutter:
  probability: 0.5
  count_range: [1, 5]
  on_towel_fraction: 0.5
  on_corner_fraction: 0.3         # of the objects on the towel, those put near a corner
  kinds: [box, sphere, cylinder, capsule, ellipsoid, mug, bottle, can, carton]
  mass_range_kg: [0.03, 0.15]
  scale_range: [0.8, 1.25]
  friction_range: [0.5, 1.0]
