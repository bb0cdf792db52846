defaults: [common, _self_]
app_name: python -m pipeline.release_detector
header: |-
  python -m pipeline.release_detector (make detectors): build a detector that towelgrasp ships.
  Runs the demo's loop at a larger size (simgen data, CPU model, threshold picked on training
  images, held-out test set, shift suite), then writes assets/detector_<channels>_v<version>.pt
  (float16 weights only; that file is what gets scored, into <out>) and the entry in
  assets/detectors.json with its SHA-256 and the scores. The ONNX graph is exported on first
  use, not shipped. Resumes when rerun; ships only a run that finished its schedule.
  Config: conf/release_detector.yaml; see docs/model_card.md.

  Usage: python -m pipeline.release_detector channels=rgbd|rgb [generation.train.n=N] [key=value ...]

  Examples:
    python -m pipeline.release_detector channels=rgbd
    python -m pipeline.release_detector channels=rgb
    python -m pipeline.release_detector channels=rgb release_dir=/tmp/my_assets out=runs/my_rgb
    # a shipped file's weights again with today's decoding (no training; its entry's training record kept):
    python -m pipeline.release_detector channels=rgbd version=6 redecode=assets/detector_rgbd_v4.pt
