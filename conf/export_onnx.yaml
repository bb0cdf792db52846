# python -m training.export_onnx checkpoint=runs/<run>/best.pt [out=...]
checkpoint: ???
out: null                  # default: the checkpoint path with .onnx
localizer_kind: null       # null: the localizer the run was trained with; else locnet | voting
localizer_checkpoint: null
opset: 17
hydra:
  run:
    dir: .
  output_subdir: null
