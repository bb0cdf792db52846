# The paper's cloth: a grid of ellipsoid bodies (MjSpec) tied by spring tendons, rendered with a skin.
defaults:
  - flexcomp
  - _self_
model: ellipsoid_grid
element_thickness_m: 0.004
tendon_stiffness: 200.0
tendon_damping: 0.5
