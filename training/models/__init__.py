"""Dense regression models of CeDiRNet-3DoF (see docs/model.md)."""

from training.models.dense_regnet import ENCODER_VARIANTS, DenseRegNet, build_dense_regnet
from training.models.encoder import ModelConfigError, extend_stem_with_zero_channels, offline_weights_path

__all__ = [
    "ENCODER_VARIANTS",
    "DenseRegNet",
    "ModelConfigError",
    "build_dense_regnet",
    "extend_stem_with_zero_channels",
    "offline_weights_path",
]
