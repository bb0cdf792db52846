# python -m training.predict input=IMAGE_FILE_FOLDER_OR_DATASET [checkpoint=runs/<run>/best.pt] [out=DIR]
# input: a canonical dataset (annotations.json; depth is read from its depth/ folders) or
# any folder of .jpg/.png images (depth, when the model needs it, from depth/<stem>.npy
# beside rgb/, or <stem>.npy next to the image).
# pretrained: a shipped detector (docs/model_card.md), RGB-D when every image has depth, else RGB;
# pretrained:rgb or pretrained:rgbd to choose; or a checkpoint file of your own run
checkpoint: pretrained
input: ???
out: predictions   # predictions.json and overlays/ land here
split: null                # for a dataset input: a conf/split name (test, novel_cloth, ...)
device: cpu
backend: torch             # torch | onnx (onnx_path, default checkpoint.onnx)
onnx_path: null
localizer_kind: null       # null: the localizer the run was trained with; locnet | locnet_lite | voting (keeps its gate)
threshold: null            # null: the run's validation threshold
# DenseRegNet's fields averaged over mirror images (training/models/flip_average.py): 1 (off), 2
# or 4 network passes an image. null: the file's own (a demo detector's inference.test_time_flips,
# which its threshold was picked with; else 1). A threshold picked with other flips is off.
test_time_flips: null
# 3-D grasps (docs/grasps3d.md) from each image's depth: null (off), a conf/camera preset
# (realsense, kinect_v2, zed2; rescaled to the image when it is a resized view), a JSON/YAML
# file with fx, fy, cx, cy (and width, height), or meta (each simgen sample's own intrinsics).
intrinsics: null
overlays: true
max_overlays: 64
defaults:
  - override hydra/job_logging: stdout   # nothing is written before the inputs are checked
  - override hydra/help: predict   # --help: conf/hydra/help/predict.yaml
  - _self_

hydra:
  run:
    dir: .
  output_subdir: null
