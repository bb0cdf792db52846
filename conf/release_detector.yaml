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
version: 1               # file name detector_<channels>_v<version>.pt
out: runs/detector/${channels}
data_root: runs/detector/data
release_dir: assets      # where the files and detectors.json are written (the package's assets)
report_command: "`python -m pipeline.release_detector channels=${channels}` (make detectors; conf/release_detector.yaml)"

generation:
  train:
    n: 3000              # 750 simulated towels x 4 views; the demo's 1000 are its first 1000
# The demo recipe (experiment=cpu_demo: ImageNet MobileNetV2, short side 256, table-height
# depth) with 5 epochs of 3000 images: 3750 steps, ~27 min at 2 threads on this CPU.
train_overrides: [experiment=cpu_demo, "data.channels=${channels}", "model.in_channels=${input_channels.${channels}}",
                  trainer.epochs=5, trainer.max_minutes=40]
input_channels: {rgb: 3, rgbd: 4}   # the network's input channels of each kind
shift_suite:
  n: 60                  # the shipped detectors' shift sets (runs/detector/data/shift) hold 60 images each
