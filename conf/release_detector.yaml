# python -m pipeline.release_detector channels=rgbd (then channels=rgb): the detectors towelgrasp
# ships. The demo's loop (conf/demo.yaml: simgen data, CPU model, threshold on training images,
# held-out test set, shift suite) at a larger size, then the release into assets/: weights-only
# float16 checkpoint (scored again as shipped) and the registry entry (pipeline/release_detector.py, docs/model_card.md).
# Both detectors train on the same generated sets (data_root). Rerunning resumes every step.
defaults:
  - demo
  - override hydra/help: release_detector   # --help: conf/hydra/help/release_detector.yaml
  - _self_

channels: rgbd           # rgbd (RGB + depth in mm) | rgb
# file name detector_<channels>_v<version>.pt (v1: the paper's loss, fp32; v3: 24 Dec; v4: v3's
# weights with 25 Dec's decoding): the next trained build is v5
version: 5
# A detector file (e.g. assets/detector_rgbd_v4.pt) to release again with today's decoding
# (unit directions, the test-time flips, a threshold picked again) instead of training.
redecode: null
# Not the demo's 30-minute budget: a build trains its planned epochs (within trainer.max_minutes)
# however long generating its 3000 images took.
budget_minutes: null
out: runs/detector/${channels}
data_root: runs/detector/data
release_dir: assets      # where the files and detectors.json are written (the package's assets)
report_command: "`python -m pipeline.release_detector channels=${channels}` (make detectors; conf/release_detector.yaml)"

generation:
  train:
    n: 3000              # 750 simulated towels x 4 views; the demo's 2000 are its first 2000
# The demo recipe (experiment=cpu_demo: ImageNet MobileNetV2, short side 256, table-height
# depth; the hard background, amp=native) with 10 epochs of 3000 images: 7500 steps, ~26 min at
# 2 threads on a 2-core AMD EPYC with bf16 units. 24 Dec, same data and test set: 5 epochs (v2,
# 3750 steps, ~13 min) scored 61.1 (rgbd) / 60.4 (rgb), 10 epochs (v3) 63.8 / 63.1.
train_overrides: [experiment=cpu_demo, "data.channels=${channels}", "model.in_channels=${input_channels.${channels}}",
                  loss.hard_background_gamma=2.0, trainer.amp=native, trainer.epochs=10, trainer.max_minutes=40]
input_channels: {rgb: 3, rgbd: 4}   # the network's input channels of each kind
shift_suite:
  n: 60                  # the shipped detectors' shift sets (runs/detector/data/shift) hold 60 images each
