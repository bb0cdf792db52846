# @package _global_
# Table II ablation: RGB input only (no depth channel), with synthetic pretraining.
defaults:
  - finetune_vicos

name: rgb_only
pretrain_run: runs/pretrain_${name}
model:
  in_channels: 3
data:
  channels: rgb
