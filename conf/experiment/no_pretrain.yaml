# @package _global_
# Table II ablation: no synthetic pretraining; fine-tune on ViCoS from ImageNet weights only.
# Add model.in_channels=3 data.channels=rgb for the RGB row.
defaults:
  - finetune_vicos

name: no_pretrain
trainer:
  init_from: null
