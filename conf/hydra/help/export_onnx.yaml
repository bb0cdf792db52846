defaults: [common, _self_]
app_name: python -m training.export_onnx
header: |-
  python -m training.export_onnx: export a checkpoint's network and its localizer to ONNX
  (input image (B, C, H, W), outputs direction, orientation and heatmap; dynamic batch,
  height and width in multiples of 32) for onnxruntime deployment; peaks and angles stay in
  Python (GraspPointDetector backend="onnx"). Config: conf/export_onnx.yaml.

  Usage: python -m training.export_onnx checkpoint=FILE [out=FILE.onnx] [localizer_kind=locnet|locnet_lite|voting] [opset=17]

  Example:
    python -m training.export_onnx checkpoint=runs/finetune_vicos/best.pt
