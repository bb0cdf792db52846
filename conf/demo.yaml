# make demo = python -m training.demo: simulate -> train -> evaluate on unseen textures -> report.
# Rerunning resumes every step (finished generation is skipped, training continues from
# last.pt within its time budget). Override anything, e.g. generation.train.n=100.
out: runs/demo
threads: 2                  # torch threads for training and evaluation

generation:
  workers: 2
  # 256x256 renders of the default camera (same field of view: fx scales with the width).
  common_overrides: [camera.width=256, camera.height=256, camera.fx=309.0195, camera.fy=309.0195, preset=fast]
  train:
    n: 400
    seed: 1
    overrides: [textures.split=train]
  test:
    n: 80
    seed: 2
    overrides: [textures.split=test]   # texture parameters never used in training

# Overrides for conf/train.yaml (the demo adds synthetic_root and run_dir).
train_overrides: [experiment=cpu_demo]

calibration_images: 100     # training images used to pick the detection threshold
candidate_threshold: 0.05   # peaks kept for the threshold sweep
gallery_images: 16

hydra:
  run:
    dir: ${out}/hydra
  output_subdir: null
