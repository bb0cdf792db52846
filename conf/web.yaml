# python -m training.web [checkpoint=runs/<run>/best.pt] [port=8080] [intrinsics=realsense]
# A web page around GraspPointDetector (training/web.py): drop a photo (and its depth), see
# the detections and approach arrows, download the predictions JSON. Needs the web extra.
# pretrained: the shipped detectors (RGB-D when a depth is uploaded, else RGB); pretrained:rgb or
# pretrained:rgbd for one of them; or a checkpoint file of your own run
checkpoint: pretrained
host: 127.0.0.1            # 0.0.0.0 to serve other machines of the network
port: 8080                 # 1-65535
device: cpu
backend: torch             # torch | onnx (onnx_path, default checkpoint.onnx)
onnx_path: null
localizer_kind: null       # null: the localizer the run was trained with; locnet | locnet_lite | voting (keeps its gate)
threshold: null            # null: the run's validation threshold
intrinsics: null           # the camera selected at first: a conf/camera preset (realsense, kinect_v2, zed2)
title: towelgrasp
max_upload_mb: 64          # the largest photo or depth file the page accepts, MB (> 0)
defaults:
  - override hydra/job_logging: stdout   # nothing is written before the inputs are checked
  - override hydra/help: web   # --help: conf/hydra/help/web.yaml
  - _self_

hydra:
  run:
    dir: .
  output_subdir: null
