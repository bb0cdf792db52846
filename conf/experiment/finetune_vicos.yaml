# @package _global_
# Stage 2 of the paper: 10 epochs on the real ViCoS train split (768x768, RGB-D), starting
# from the synthetic pretraining weights.
defaults:
  - override /model: convnext_base
  - override /data: vicos

name: finetune_vicos
pretrain_run: runs/pretrain_synthetic
trainer:
  init_from: ${pretrain_run}/last.pt
