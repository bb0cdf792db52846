# @package _global_
# CeDiRNet-3DoF (the default method): DenseRegNet (conf/model/*.yaml without a method prefix),
# the direction/orientation targets and the paper's uncertainty-weighted L1 losses (the sigmas
# are learnable and optimised), decoded by the frozen localizer (conf/localizer) and peaks.
method:
  _target_: training.methods.CeDiRNetMethod
  localizer: ${localizer}
loss:
  _target_: training.losses.CeDiRNetLoss
  uncertainty_weighting: true
  predict_angle: ${model.predict_angle}
  # 0: the paper's loss (the background's half of the direction weight spread evenly). > 0 moves
  # it onto the pixels the network gets most wrong, weight ~ (error / mean error) ** gamma, capped
  # at hard_background_cap x the mean (training/losses.py). The CPU demo and make compare use 2.0.
  hard_background_gamma: 0.0
  hard_background_cap: 20.0
