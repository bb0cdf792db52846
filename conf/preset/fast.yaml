# @package _global_
# Faster, slightly rougher samples: looser settling, shorter budget, smaller shadows, less anti-aliasing.
crumple:
  settle:
    max_time_s: 4.5
    speed_threshold_m_s: 0.08
render:
  shadow_size: 512
  multisamples: 2
