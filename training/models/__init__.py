"""Models: CeDiRNet-3DoF's DenseRegNet (docs/model.md) and the Table IV baselines' networks
(docs/baselines.md)."""

from training.models.dense_regnet import DenseRegNet, build_dense_regnet
from training.models.detr import DETR_VARIANTS, CornerDetr, build_detr
from training.models.encoder import (
    ENCODER_VARIANTS,
    ModelConfigError,
    extend_stem_with_zero_channels,
    offline_weights_path,
)
from training.models.faster_rcnn import FASTER_RCNN_VARIANTS, build_faster_rcnn
from training.models.keypoint_net import KEYPOINT_VARIANTS, KeypointNet, build_keypoint_net

__all__ = [
    "DETR_VARIANTS",
    "ENCODER_VARIANTS",
    "FASTER_RCNN_VARIANTS",
    "KEYPOINT_VARIANTS",
    "CornerDetr",
    "DenseRegNet",
    "KeypointNet",
    "ModelConfigError",
    "build_dense_regnet",
    "build_detr",
    "build_faster_rcnn",
    "build_keypoint_net",
    "extend_stem_with_zero_channels",
    "offline_weights_path",
]
