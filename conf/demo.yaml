# make demo = python -m training.demo: simulate -> train -> evaluate on unseen textures -> report.
# Rerunning resumes every step (finished generation is skipped, training continues from
# last.pt within its time budget). Override anything, e.g. generation.train.n=100.
out: runs/demo
threads: 2                  # torch threads; the one data worker needs ~10 % of a core (channels_last training: 2.1x one thread)

generation:
  workers: 2
  # 256x256 renders of the default camera (same field of view: fx scales with the width).
  # Settling at 0.12 m/s (labels are read from the same final state as the render, so they
  # stay exact) rejected 27 % of attempts instead of 68 % in a trial, about 3x faster.
  common_overrides: [camera.width=256, camera.height=256, camera.fx=309.0195, camera.fy=309.0195, preset=fast,
                     crumple.settle.speed_threshold_m_s=0.12, crumple.settle.max_time_s=6]
  train:
    n: 1000
    seed: 1
    overrides: [textures.split=train]
  test:
    n: 100
    seed: 2
    overrides: [textures.split=test]   # texture parameters never used in training

# Overrides for conf/train.yaml (the demo adds synthetic_root and run_dir).
train_overrides: [experiment=cpu_demo]

calibration_images: 100     # training images used to pick the detection threshold
candidate_threshold: 0.05   # peaks kept for the threshold sweep
gallery_images: 16
report_tags: [crumple_mode, visible_corners, clutter]   # simgen tags of the report's breakdown table

hydra:
  run:
    dir: ${out}/hydra
  output_subdir: null
