# python -m training.export_onnx checkpoint=runs/<run>/best.pt [out=...]
defaults:
  - override hydra/help: export_onnx   # --help: conf/hydra/help/export_onnx.yaml
  - override hydra/job_logging: stdout   # nothing is written before the inputs are checked
  - _self_

checkpoint: ???
out: null                  # default: the checkpoint path with .onnx
localizer_kind: null       # null: the localizer the run was trained with; else locnet | locnet_lite | voting (keeps its gate)
localizer_checkpoint: null
opset: 17
hydra:
  run:
    dir: .
  output_subdir: null
