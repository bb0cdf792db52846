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
