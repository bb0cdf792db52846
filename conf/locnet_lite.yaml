# LocNet lite: the paper's LocNet with a decoder that stops at half resolution and narrower
# context and decoder widths, about 2.2x faster on a CPU (training/localization/locnet.py).
#   python -m training.localization.locnet_train --config-name locnet_lite
# The shipped assets/locnet_lite_v1.pt was made with these settings (assets/locnet_lite_v1.json).
defaults:
  - locnet
  - _self_

out: assets/locnet_lite_v1.pt

model:
  dilated_channels: 16
  decoder_channels: [32, 16, 8]
  output_stride: 2
  # DenseRegNet's vectors are shorter than the training fields' unit vectors; trained without
  # this, the lite LocNet trusted their length and scored the demo's corners near zero
  unit_input: true
