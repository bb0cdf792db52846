# @package _global_
# Slower, closer to the physics: Newton solver, smaller step, stricter settling, sharper shadows.
crumple:
  physics:
    solver: Newton
    timestep_s: 0.003
    iterations: 50
    contact_solref: [0.006, 1.0]
  settle:
    speed_threshold_m_s: 0.02
    max_time_s: 9.0
render:
  shadow_size: 2048
  multisamples: 8
