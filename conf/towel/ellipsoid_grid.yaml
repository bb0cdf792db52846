# The paper's cloth: a grid of ellipsoid bodies (MjSpec) tied by spring tendons with length
# limits, rendered with a skin. Its light elements need a 2 ms step (slower than flexcomp).
defaults:
  - flexcomp
  - _self_
model: ellipsoid_grid
element_thickness_m: 0.004
tendon_stiffness: 5.0
tendon_damping: 0.002
timestep_s: 0.002
contact_solref: [0.004, 1.0]
