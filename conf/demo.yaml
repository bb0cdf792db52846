# make demo = python -m pipeline.demo: simulate -> train -> evaluate on unseen textures -> report.
# Rerunning resumes every step (finished generation is skipped, training continues from
# last.pt within its time budget). Override anything, e.g. generation.train.n=100.
defaults:
  - override hydra/help: demo   # --help: conf/hydra/help/demo.yaml (pipeline.shift_suite: shift_suite.yaml)
  - override hydra/job_logging: stdout   # nothing is written before the inputs are checked
  - _self_

out: runs/demo
data_root: ${out}/data   # generated sets: train/, test/, shift/<set>/ (detector builds share one)
threads: 2                  # torch threads; the one data worker needs ~10 % of a core (channels_last training: 2.1x one thread)

generation:
  workers: 2
  # simgen's default robot-like camera (per-sample aspect 1:1, 4:3 or 16:9; towel 8-70 % of
  # the frame width), rendered with the short side at 256 px (256x256, 341x256, 455x256),
  # and its other v2 defaults (rooms, hard negatives, ViCoS configuration recipes).
  # Settling at 0.12 m/s (labels are read from the same final state as the render, so they
  # stay exact) rejected 27 % of attempts instead of 68 % in a v1 trial, about 3x faster.
  common_overrides: [camera.short_side=256, preset=fast, crumple.settle.speed_threshold_m_s=0.12,
                     crumple.settle.max_time_s=6]
  # Sized to the 30-minute budget. simgen's default 4 views per simulated configuration make a
  # sample ~0.5 s of CPU with these overrides on a 2-core AMD EPYC (one view each: ~1.5 s), so the
  # 2000 + 160 images take ~10 min on 2 workers, training gets ~15 min, the shift suite ~2 min.
  # More towels beat more steps: 24 Dec, 15 training minutes (~4070 steps) on the same test set,
  # held-out F1@20 60.3 from 1000 images (250 towels), 63.0 from 2000 (500 towels; the first 1000
  # are the same); 18 minutes on the 1000 scored 61.2.
  train:
    n: 2000
    seed: 1
    overrides: [textures.split=train]
  test:
    n: 160   # 40 simulated towels
    seed: 2
    overrides: [textures.split=test]   # texture parameters never used in training

# Overrides for conf/train.yaml (the demo adds synthetic_root and run_dir). The hard background
# (training/losses.py): in make compare's 5-minute runs (22 Dec, seeds 0 and 1, RGB) F1@20 went
# from 46.0 and 42.5 to 50.3 and 46.5, precision from 35 to 42 % at the same recall.
# The demo fills its training minutes: up to 24 epochs, and cpu_demo's trainer.fit_to_budget ends
# the LR schedule at the steps the budget holds at the measured pace (a fast machine used to stop
# at 8 epochs with minutes to spare). amp=native: bf16 autocast where the CPU has bf16 units
# (1.27x faster steps on a 2-core AMD EPYC, benchmarks/bench_precision.py), fp32 elsewhere. 24 Dec, on the same sets: 8 epochs
# fp32 (2000 steps, 8.2 min) 58.1; 8 epochs bf16 (2000 steps, 7.2 min) 57.8; 16 epochs bf16 (4047 steps, 14.2 min) 60.3.
# Folded towels drawn twice as often (data.train.sample_weights; docs/training.md "Sample weights"):
# 24 Dec, the demo's sets at a fixed 1500 steps, seeds 0 and 1: held-out F1@20 56.5 and 55.2 against
# 56.3 and 53.2, fold_2x 42.3 and 32.3 against 31.9 and 27.2.
train_overrides: [experiment=cpu_demo, loss.hard_background_gamma=2.0, trainer.amp=native, trainer.epochs=24,
                  "data.train.sample_weights={configuration:{fold_1x:2.0,fold_2x:2.0}}"]
# The whole demo's wall-clock budget: training gets what this invocation's generation left (the
# shift suite's sets are generated before training, with the others), less after_training_minutes
# for the evaluation and the suite's scoring, at most cpu_demo's trainer.max_minutes (19) and at
# least min_training_minutes (pipeline.demo.training_minutes). Measured on a 2-core machine with
# the sets in place: evaluation 0.2-0.4 min, the suite's scoring 0.3. (The suite's generation,
# 2-5 minutes with the machine's speed, used to come after training, inside a fixed 4.5-minute
# reserve: on 24 Dec's slow phase the demo ended at 31.1 minutes.) null: train for trainer.max_minutes.
budget_minutes: 30
# 1.5 before the 4 test-time flips; 25 Dec 11:40, the machine slow: evaluation 1.8, the suite's scoring 1.4
after_training_minutes: 3.5
min_training_minutes: 5

calibration_images: 100     # training images used to pick the detection threshold
# DenseRegNet's fields averaged over 4 mirror images (training/models/flip_average.py): 1 = off,
# 2 = left-right, 4 = also up-down and both. Calibration, evaluation, the shift suite and the
# detector file (inference.test_time_flips) all use them. 25 Dec, the demo's held-out set, same
# weights, unit directions: F1@20 65.0 -> 68.3 (shipped RGB v3), 66.1 -> 70.2 (RGB-D v3), 44.9 ->
# 48.2 (a 401-step demo model), 56.7 -> 58.7 (the 1706-step demo of 11:18), for 4 network passes
# an image (evaluation ~1.8 min instead of ~0.5 on the slow machine of 11:18).
test_time_flips: 4
# Peaks kept for the threshold sweep. Gated scores of a hard-background model are low (the best
# threshold on training images was 0.002-0.007 in 22 Dec's trials), and at 0.05 the sweep had no
# lower thresholds to try: the calibration's choice sat at the floor.
candidate_threshold: 0.001
gallery_images: 16
report_tags: [crumple_mode, visible_corners, clutter, towel_scale, camera_aspect]   # simgen tags of the report's breakdown table
# (towel_scale: the towel's width in the frame, small < 20 % <= medium < 40 % <= large)
# (the ViCoS configuration class, tag `configuration`, has its own table in the paper's class order)

# Held-out sets that each move one axis away from the training distribution (pipeline.shift_suite;
# docs/shift_suite.md). Each set's overrides are added to generation.common_overrides; every set
# but unseen_textures keeps the training textures, so only its own axis moves. `reuse: test` scores
# the demo's test set instead of generating another. Rerun alone: python -m pipeline.shift_suite
shift_suite:
  enabled: true
  n: 40                  # images per generated set: 10 simulated towels, 4 views each (two sets generate at a time)
  reference: in_distribution
  target_ratio: 0.9      # a set passes when its F1@20 is at least this fraction of the reference's
  sets:
    in_distribution:
      description: the training distribution with a new seed (the reference row).
      seed: 11
      n: 60                  # every ratio divides by it: 1.5x the towels of the other sets
      overrides: [textures.split=train]
    unseen_textures:
      description: texture parameters never used in training (the demo's main test set).
      reuse: test
    small_towel_wide_frame:
      description: 16:9 frames only, camera 1.3-1.6 m away (a small towel in a wide view).
      seed: 12
      overrides: [textures.split=train, camera.aspect=16:9, "camera.distance_range_m=[1.3,1.6]"]
    room_furniture:
      description: a smaller, fuller room than training's (more furniture, 4-8 hard negatives near the towel).
      seed: 13
      overrides: [textures.split=train, scene=room_dense]
    hard_light:
      description: hard sun light only, deep sharp shadows (training draws sun, soft and lamps equally).
      seed: 14
      overrides: [textures.split=train, lights=sun]
    folded_only:
      description: folded towels only (ViCoS classes fold_1x and fold_2x; a towel that missed both is simulated again).
      seed: 15
      overrides: [textures.split=train, crumple=folded_only]   # conf/crumple/folded_only.yaml: the other 8 classes at 0, misses rejected
      cost: 4                # 5.9 s of CPU per image (a missed fold is simulated again) against ~1.5: generated first
    kinect_v2_frame:
      description: the ViCoS Kinect V2 camera (1920x1080 intrinsics) scaled to short side 256.
      seed: 16
      overrides: [textures.split=train, camera=kinect_v2]

hydra:
  run:
    dir: .
  output_subdir: null
