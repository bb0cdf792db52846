defaults: [common, _self_]
app_name: python -m training.localization.locnet_train
header: |-
  python -m training.localization.locnet_train (make train-locnet): train LocNet, the small
  network that turns a predicted direction field into a corner heatmap, on synthetic direction
  fields (no images needed), then score it and the training-free voting localizer on held-out
  fields. The shipped assets/locnet_v1.pt was made with the defaults. Config: conf/locnet.yaml.
  The lite LocNet (assets/locnet_lite_v1.pt, half-resolution decoder, unit vectors):
  --config-name locnet_lite (conf/locnet_lite.yaml).

  Usage: python -m training.localization.locnet_train [out=FILE.pt] [max_minutes=M] [key=value ...]

  Example:
    python -m training.localization.locnet_train out=runs/locnet.pt max_minutes=2
