# @package _global_
# Faster, slightly rougher samples: looser settling, shorter budgets, fewer clutter objects,
# smaller shadow maps and less anti-aliasing. Same physics step and solver as the default.
scene:
  clutter:
    count_range: [1, 3]
crumple:
  settle:
    max_time_s: 4.5
    speed_threshold_m_s: 0.12
    clutter_max_time_s: 1.0
render:
  shadow_size: 512
  multisamples: 2
