# @package _global_
# Table II ablation: fixed (equal) loss weights instead of learnt uncertainty weighting.
# Pretrain with the same override: python -m training experiment=pretrain_synthetic
#   loss.uncertainty_weighting=false name=pretrain_no_uncertainty
defaults:
  - finetune_vicos

name: no_uncertainty
pretrain_run: runs/pretrain_${name}
loss:
  uncertainty_weighting: false
