# @package _global_
# Stage 1 of the paper: 10 epochs on synthetic data (512x512, RGB-D), ImageNet-initialised
# encoder. The paper's encoder is ConvNeXt-B (GPU); on a CPU use model=mobilenetv2.
defaults:
  - override /model: convnext_base
  - override /data: synthetic

name: pretrain_synthetic
