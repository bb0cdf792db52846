# @package _global_
# CPU-scale training (used by training.demo): ImageNet MobileNetV2 (offline weights),
# RGB-D at 256x256, a time budget, a higher learning rate for a short run.
defaults:
  - override /model: mobilenetv2
  - override /data: synthetic

name: cpu_demo
data:
  size: 256
  train:
    cache_dir: ${run_dir}/cache
    geometric:            # a few hundred images must generalise: add flips and transposition
      _target_: training.data.GeometricAugmentation
optim:
  optimizer:
    lr: 5.0e-4
trainer:
  # Sized so the poly schedule runs to its end inside the budget (~0.5 s per batch of 4 with
  # 2 threads and channels_last): a run cut off by max_minutes would stop with the LR still high.
  epochs: 7
  num_workers: 1
  max_minutes: 16
  eval_size: null
  checkpoint_every_steps: 200
  image_log_every_steps: 200
