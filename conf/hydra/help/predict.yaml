defaults: [common, _self_]
app_name: python -m training.predict
header: |-
  python -m training.predict: run a detector over a single image, a folder of images of any
  size or a dataset, print the detections (first 10 images) and write predictions.json (the
  evaluation package's format) and overlay images with approach arrows. Without checkpoint=
  it runs a shipped detector (docs/model_card.md): the RGB-D one when every image has depth,
  else the RGB one. Depth is read from depth/STEM.npy beside rgb/, or STEM.npy next to the
  image (millimetres). Config: conf/predict.yaml; see docs/training.md.

  Usage: python -m training.predict input=IMAGE_OR_FOLDER [checkpoint=pretrained|pretrained:rgb|FILE] [out=DIR] [key=value ...]

  Examples:
    python -m training.predict input=photo.jpg
    python -m training.predict input=photo.jpg checkpoint=pretrained:rgb intrinsics=realsense
    python -m training.predict checkpoint=runs/finetune_vicos/best.pt input=/data/vicos_towels split=test out=runs/pred
