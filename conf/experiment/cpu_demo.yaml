# @package _global_
# CPU-scale training (used by pipeline.demo): ImageNet MobileNetV2 (offline weights),
# RGB-D with the short side at 256 (aspect kept: 256x256 random crops for training, whole
# frames for evaluation), depth as height above the table, a time budget, a higher
# learning rate for a short run.
defaults:
  - override /model: mobilenetv2
  - override /data: synthetic

name: cpu_demo
data:
  size: 256
  # Not the paper's stretch: simgen v2 frames are 1:1, 4:3 or 16:9, and squashing a 16:9
  # frame to a square turns a right-angled corner lying diagonally into a 121 degree one.
  resize: short_side
  # Not the paper's absolute depth: on the same 1000/100 demo images, held-out F1@20 went
  # from 0.821 (absolute) to 0.844 (see dataset_contract/depth.py for why).
  depth_encoding: table_height
  train:
    cache_dir: ${run_dir}/cache
    geometric:            # a few hundred images must generalise: add flips and transposition
      _target_: training.data.GeometricAugmentation
# DenseRegNet's own distance channel gates LocNet's heatmap (training/localization/distance_gate.py):
# on simgen 2.5's demo test set it took F1@20 from 50.2 to 55.9 with the same weights. Strength 8
# (4 until 24 Dec): on three demo checkpoints the F1 on their own training images, where the
# threshold is picked, rose with the strength (68.0 -> 68.6 and 68.2 -> 69.6 from 4 to 8), and so
# did the held-out F1 (60.3 -> 61.7, 62.0 -> 63.0, 57.5 -> 58.6; docs/model.md, "Localizers").
localizer:
  distance_gate: 8.0
  # LocNet reads unit vectors, the fields it learned from (training/localization/unit_directions.py):
  # 25 Dec, the demo's held-out set with the same weights, F1@20 63.5 -> 65.0 (shipped RGB v3),
  # 64.9 -> 66.1 (RGB-D v3), 44.0 -> 44.9 (a 401-step demo model), 56.8 -> 56.7 (a 1706-step one).
  unit_directions: true
optim:
  optimizer:
    lr: 5.0e-4
trainer:
  # The learning rate ramps up over the first 100 steps (training/warmup.py): the random decoder's
  # first Adam steps no longer move the ImageNet encoder at the full rate. 25 Dec, make compare's
  # protocol (CeDiRNet, RGB, 5 min, ~530 steps), seeds 0-2: F1@20 49.9 / 46.9 / 47.1 against
  # 46.3 / 47.5 / 44.8 without (means 48.0 and 46.2), and in 12 minutes (seed 0, ~1260 steps) 56.1
  # against 54.2 (docs/training.md, "Learning-rate warm-up").
  warmup_steps: 100
  # Sized so the poly schedule runs to its end inside the budget (~0.43 s per batch of 4 with
  # 2 threads and channels_last: 8 epochs of 1000 images are 2000 steps, ~14.5 min; the demo itself
  # plans up to 24 epochs and lets fit_to_budget end them, conf/demo.yaml):
  # a run cut off by max_minutes would stop with the learning rate still high. On 15 Dec's data
  # with the paper's loss, 9 epochs (2250 steps) scored F1@20 52.1 and 3x the images with 3750
  # steps 53.8 (the shipped RGB-D detector v1); with the hard background, twice the steps do pay
  # (detector v2 -> v3 on 3000 images, 3750 -> 7500 steps: 61.1 -> 63.8, conf/release_detector.yaml).
  epochs: 8
  num_workers: 1
  max_minutes: 19
  # On a machine slower than planned the schedule is shortened to what fits in those 19
  # minutes (it still ends at a learning rate of 0) instead of being cut at step ~1600.
  fit_to_budget: true
  eval_size: null
  # The default threshold of a run's checkpoints (and its validation). Strength 8 scores are far
  # below LocNet's ~1: the demo's calibrations on training images picked 0.004-0.011 (0.15, set
  # for strength 4, found 2 % of the corners of 24 Dec's demo model); the demo stores its own
  # threshold in runs/demo/detector.pt.
  peak_threshold: 0.006
  checkpoint_every_steps: 200
  image_log_every_steps: 200
