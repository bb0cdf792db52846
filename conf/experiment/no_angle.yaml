# @package _global_
# Table II ablation: no angle regression (direction head only; angles are not predicted).
defaults:
  - finetune_vicos

name: no_angle
pretrain_run: runs/pretrain_${name}
model:
  predict_angle: false
