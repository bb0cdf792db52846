# Default cloth: a MuJoCo flexcomp grid (shell elasticity with bending plasticity).
# Ranges are drawn per sample; see docs/simgen.md for where the numbers come from.
model: flexcomp
side_range_m: [0.24, 0.45]        # each side; the paper's range
grid_spacing_m: 0.03              # a vertex every 3 cm, as the paper's ellipsoid grid
areal_density_range_kg_m2: [0.15, 0.50]
young_range_pa: [1.0e7, 4.0e7]    # log-uniform; bending stiffness 1.1e-5 to 4.5e-5 N m: soft enough that a laid-over corner stays
thickness_m: 2.3e-4
poisson: 0.3
damping: 0.01
yield_range: [0.0002, 0.001]      # bending yield strain: creases set instead of springing back (lower = softer set)
friction_range: [0.5, 1.0]
radius_m: 0.003
selfcollide: auto
air_damping_per_s: 2.0
element_thickness_m: 0.004
tendon_stiffness: 5.0
tendon_damping: 0.002
timestep_s: null                  # null = crumple.physics.timestep_s
contact_solref: null
