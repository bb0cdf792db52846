# The simulated sequence: drop from 70 cm with tilt, in-air forces, grasp actions, folds, settling.
mode_weights: {drop: 0.2, hang_drop: 0.2, crumple: 0.3, fold: 0.3}
drop_height_m: 0.70
drop_xy_jitter_m: 0.05
tilt_max_deg: 60.0
air_force_count_range: [0, 3]
air_force_weight_range: [0.2, 0.8]     # multiples of the towel weight, for 0.05-0.1 s
action_count_range: [1, 3]
action_kinds: [drag, lift, push, tuck]   # tuck: a corner folded under
fold_count_range: [1, 2]
fold_fraction_range: [0.35, 0.75]      # fold line; > 0.5 lays the flap over the far corners
hang_time_range_s: [0.6, 1.2]
grasp_frequency_rad_s: 12.0
grasp_force_cap_weights: 4.0
physics:
  # accurate CG solves settle the towel much sooner than cheap ones (docs/simgen.md)
  timestep_s: 0.005
  solver: CG
  iterations: 60
  motion_iterations: 60           # while falling / grasping; settling always uses `iterations`
  tolerance: 1.0e-8
  cone: elliptic
  impratio: 10.0
  contact_solref: [0.01, 1.0]     # time constant >= 2 timesteps
  contact_solimp: [0.95, 0.99, 0.0005]
settle:
  speed_threshold_m_s: 0.08        # max vertex/object displacement per window / window length ...
  hold_time_s: 0.08               # ... below this in two consecutive windows = settled
  max_time_s: 6.0
  clutter_max_time_s: 1.5
  relax_damping_per_s: 8.0        # vertex damping once all actions are done (path to rest only)
  clutter_solver: Newton          # heavy objects on light cloth vertices: CG jitters, Newton settles
  clutter_tolerance: 1.0e-5
  explode_speed_m_s: 25.0
  penetration_tolerance_m: 0.006
