# simgen v1's sequence: drop from 70 cm with tilt, in-air forces, grasp actions, folds, settling.
# Every mode is listed (Hydra merges mappings, so an option that sets one weight must zero the rest).
mode_weights: {flat: 0.0, drop: 0.2, hang_drop: 0.2, crumple: 0.3, fold: 0.3, targeted: 0.0}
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
# targeted mode: aim each sample at a ViCoS configuration class (dataset_contract.configurations)
target_classes: {4_table: 1.0, 2_cloth_2_table: 1.0, 2_cloth_1_table: 1.0, 2_table: 1.0, 1_table_1_cloth: 1.0,
                 3_cloth_1_table: 1.0, 1_cloth_1_table_crumpled: 1.0, 2_cloth: 1.0, fold_1x: 1.0, fold_2x: 1.0}
max_class_retries: 3               # re-plans from the laid-down towel when the settled class misses the target
class_retries: {}                  # per-class max_class_retries, e.g. {fold_2x: 5}
# A recipe's waypoint (simgen.recipes.WAYPOINTS: fold_2x passes fold_1x) is dropped after this many
# misses from it, and the next try re-plans from the laid-down towel: a first fold that leaves the
# towel where the second cannot quarter it misses every time (24 Dec, 24 towels aimed at fold_2x,
# seed 7, 6 retries: kept to the end 8 reached, CPU 1.62 s a sample; dropped after 2 misses 10, 1.46 s).
waypoint_retries: 2
wrinkle_probability: 0.5           # chance of a push or twist step in a recipe
lay_height_range_m: [0.02, 0.08]   # recipes start from a towel spread out by hand
lay_tilt_max_deg: 6.0
step_pause_max_s: 0.3              # after a step's grasps, wait up to this long ...
step_pause_speed_m_s: 0.15         # ... for the towel to slow below this speed
grasp_frequency_rad_s: 12.0
grasp_force_cap_weights: 4.0
physics:
  # accurate CG solves settle the towel much sooner than cheap ones (docs/simgen.md)
  timestep_s: 0.0075              # 7.5 ms: 25 % fewer steps than 5 ms, same class hit rate (docs/simgen.md)
  solver: CG
  iterations: 60
  motion_iterations: 60           # while falling / grasping; settling always uses `iterations`
  tolerance: 1.0e-8
  cone: elliptic
  impratio: 10.0
  contact_solref: [0.015, 1.0]    # time constant >= 2 timesteps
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
  rescue_max_time_s: 0.6          # a sunken towel is settled again with stiff contacts (2.5 ms steps, 5 ms
  rescue_timestep_s: 0.0025       # time constant) for up to this long before it is rejected; 0: reject at once
  rescue_solref_timeconst_s: 0.005
  check_speed_m_s: 0.05           # a targeted try is judged once every vertex is slower than this ...
  check_after_max_s: 0.4          # ... or this long after its last step (a miss is then re-planned)
