# @package _global_
# Table II ablation: one shared output head for direction and orientation (no separate 3-DoF head).
defaults:
  - finetune_vicos

name: shared_head
pretrain_run: runs/pretrain_${name}
model:
  separate_heads: false
