# @package _global_
# Faster, slightly rougher samples: fewer solver iterations, shorter settle budget, smaller shadows.
crumple:
  physics:
    iterations: 20
  settle:
    max_time_s: 5.0
render:
  shadow_size: 512
  multisamples: 2
