defaults: [common, _self_]
app_name: python -m training.web
header: |-
  python -m training.web: serve a web page around a detector (by default the shipped ones: RGB-D
  when a depth is uploaded, else RGB; docs/model_card.md). Drop a photo (.jpg/.png)
  and, optionally, its depth (.npy or 16-bit .png, mm) and a camera; the page draws the
  detections and approach arrows, lists them (with 3-D grasp points when depth and a camera are
  given) and offers the predictions JSON for download. Needs the web extra
  (pip install -e '.[web]'). Config: conf/web.yaml.

  Usage: python -m training.web [checkpoint=pretrained|pretrained:rgb|FILE] [port=8080] [host=127.0.0.1] [intrinsics=PRESET] [key=value ...]

  Examples:
    python -m training.web
    python -m training.web checkpoint=runs/demo/train/last.pt
    python -m training.web checkpoint=runs/finetune_vicos/best.pt host=0.0.0.0 port=8000 intrinsics=realsense
