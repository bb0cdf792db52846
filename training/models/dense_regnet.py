"""DenseRegNet of CeDiRNet-3DoF (Tabernik et al., "Center Direction Network for Grasping
Point Localization on Cloths").

A timm encoder (strides 4/8/16/32), an FPN decoder that merges all levels at stride 4,
and the "3-DoF dense output head" that regresses, for every pixel,

* ``direction`` (B, 3, H, W): channel 0 = (c_x - p_x) / R, channel 1 = (c_y - p_y) / R,
  channel 2 = log10(R + 1), where c is the nearest visible corner, p the pixel and R = |c - p|
  in pixels of the input image. In the paper's words channel 0 is cos(phi) and channel 1
  is sin(phi) for the direction angle phi = atan2(c_y - p_y, c_x - p_x) (image axes, y down).
* ``orientation`` (B, 2, H, W): channel 0 = sin(theta), channel 1 = cos(theta) of the
  nearest corner's approach angle theta in the ViCoS convention (dataset_contract.angles).

Input: (B, in_channels, H, W), RGB scaled to [0, 1] (and depth normalised to [0, 1] as the
4th channel). ImageNet mean/std normalisation happens inside the model so that training,
inference and ONNX export cannot disagree about it. Any H, W works: the input is padded to
a multiple of 32 internally and the outputs are cropped back.
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn

from training.models.encoder import ModelConfigError, create_encoder
from training.models.upsampled_conv import upsampled_conv3x3

IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)
#: Depth in [0, 1] is centred the same way so that every input channel has a similar range.
DEPTH_MEAN = 0.5
DEPTH_STD = 0.25
#: Output stride of the decoder; the heads upsample by this factor.
DECODER_STRIDE = 4
#: Inputs are padded to a multiple of the deepest encoder stride.
INPUT_MULTIPLE = 32


def _group_norm(channels: int) -> nn.GroupNorm:
    """GroupNorm(32) as in the paper, with fewer groups for the narrow test variants."""
    return nn.GroupNorm(math.gcd(32, channels), channels)


# ----------------------------------------------------------------------------- blocks


class ConvNormReLU(nn.Sequential):
    """Conv3x3 -> GroupNorm -> ReLU."""

    def __init__(self, in_channels: int, out_channels: int) -> None:
        super().__init__(
            nn.Conv2d(in_channels, out_channels, 3, padding=1, bias=False),
            _group_norm(out_channels),
            nn.ReLU(inplace=True),
        )


class UpsampleBlock(nn.Module):
    """ConvNormReLU followed by an optional bilinear x2 upsampling."""

    def __init__(self, in_channels: int, out_channels: int, upsample: bool) -> None:
        super().__init__()
        self.block = ConvNormReLU(in_channels, out_channels)
        self.upsample = upsample

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = self.block(x)
        if self.upsample:
            x = F.interpolate(x, scale_factor=2.0, mode="bilinear", align_corners=False)
        return x


class SegmentationBranch(nn.Sequential):
    """Brings one pyramid level from its stride to stride 4 (one block per x2 step)."""

    def __init__(self, pyramid_channels: int, segmentation_channels: int, upsamplings: int) -> None:
        blocks = [UpsampleBlock(pyramid_channels, segmentation_channels, upsample=upsamplings > 0)]
        for _ in range(1, upsamplings):
            blocks.append(UpsampleBlock(segmentation_channels, segmentation_channels, upsample=True))
        super().__init__(*blocks)


# ----------------------------------------------------------------------------- decoder and heads


class FPNDecoder(nn.Module):
    """Feature pyramid (top-down, add) + per-level branches merged by addition at stride 4.

    Input: 4 feature maps at strides (4, 8, 16, 32) with ``encoder_channels`` widths.
    Output: (B, segmentation_channels, H/4, W/4).
    """

    def __init__(self, encoder_channels: list[int], encoder_strides: list[int], pyramid_channels: int,
                 segmentation_channels: int, dropout: float) -> None:
        super().__init__()
        self.lateral = nn.ModuleList(nn.Conv2d(c, pyramid_channels, 1) for c in encoder_channels)
        self.branches = nn.ModuleList(
            SegmentationBranch(pyramid_channels, segmentation_channels, int(round(math.log2(s / DECODER_STRIDE))))
            for s in encoder_strides
        )
        self.dropout = nn.Dropout2d(p=dropout)

    def forward(self, features: list[torch.Tensor]) -> torch.Tensor:
        pyramid = [None] * len(features)
        top = self.lateral[-1](features[-1])
        pyramid[-1] = top
        for level in range(len(features) - 2, -1, -1):
            lateral = self.lateral[level](features[level])
            top = lateral + F.interpolate(top, size=lateral.shape[-2:], mode="nearest")
            pyramid[level] = top
        merged = self.branches[0](pyramid[0])
        for branch, level_map in zip(self.branches[1:], pyramid[1:]):
            merged = merged + branch(level_map)
        return self.dropout(merged)


class DenseHead(nn.Sequential):
    """Conv3x3 -> GroupNorm -> ReLU -> bilinear x4 -> Conv3x3 to ``out_channels``.

    The last two run as one low-resolution convolution (:func:`upsampled_conv3x3`, the same
    function up to float rounding): the full-resolution 3x3 convolution to 2-3 channels was
    a CPU training step's slowest layer. The modules stay, so the weights keep their names.
    """

    def __init__(self, in_channels: int, hidden_channels: int, out_channels: int) -> None:
        super().__init__(
            ConvNormReLU(in_channels, hidden_channels),
            nn.Upsample(scale_factor=DECODER_STRIDE, mode="bilinear", align_corners=False),
            nn.Conv2d(hidden_channels, out_channels, 3, padding=1),
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        output = self[2]
        return upsampled_conv3x3(self[0](x), output.weight, output.bias, DECODER_STRIDE)


# ----------------------------------------------------------------------------- model


class DenseRegNet(nn.Module):
    """CeDiRNet-3DoF dense regressor: image -> direction field (+ orientation field).

    ``separate_heads=True``: a direction head (3 outputs) and an orientation head
    (2 outputs), the paper's full model. ``False``: one shared head with 5 (or 3) outputs,
    the Table II "without separate 3-DoF head" ablation. ``predict_angle=False`` drops the
    orientation output (Table II "without angle regression").

    ``freeze_encoder_norm=True`` keeps the encoder's BatchNorm layers on their pretrained
    running statistics in training too (their scale and shift still learn): with 4 images
    per batch, batch statistics are noisy and the running averages drift away from what
    the pretrained weights expect. Encoders with LayerNorm (ConvNeXt) are unaffected.
    """

    def __init__(self, encoder: nn.Module, feature_positions: list[int], encoder_channels: list[int],
                 in_channels: int, separate_heads: bool, predict_angle: bool, pyramid_channels: int,
                 segmentation_channels: int, dropout: float, freeze_encoder_norm: bool = False) -> None:
        super().__init__()
        self.encoder = encoder
        self.freeze_encoder_norm = freeze_encoder_norm
        self.feature_positions = list(feature_positions)
        self.in_channels = in_channels
        self.separate_heads = separate_heads
        self.predict_angle = predict_angle
        self.decoder = FPNDecoder(encoder_channels, [4, 8, 16, 32], pyramid_channels, segmentation_channels, dropout)
        hidden = max(segmentation_channels // 2, 1)
        if separate_heads:
            self.direction_head = DenseHead(segmentation_channels, hidden, 3)
            self.orientation_head = DenseHead(segmentation_channels, hidden, 2) if predict_angle else None
        else:
            self.shared_head = DenseHead(segmentation_channels, hidden, 5 if predict_angle else 3)
        mean = list(IMAGENET_MEAN) + [DEPTH_MEAN] * max(in_channels - 3, 0)
        std = list(IMAGENET_STD) + [DEPTH_STD] * max(in_channels - 3, 0)
        self.register_buffer("input_mean", torch.tensor(mean[:in_channels]).view(1, -1, 1, 1), persistent=False)
        self.register_buffer("input_std", torch.tensor(std[:in_channels]).view(1, -1, 1, 1), persistent=False)
        self._init_decoder_and_heads()

    def _init_decoder_and_heads(self) -> None:
        """Xavier-normal (gain 0.1) for every decoder/head convolution, as in the paper."""
        modules = list(self.decoder.modules())
        for name in ("direction_head", "orientation_head", "shared_head"):
            head = getattr(self, name, None)
            if head is not None:
                modules += list(head.modules())
        for module in modules:
            if isinstance(module, nn.Conv2d):
                nn.init.xavier_normal_(module.weight, gain=0.1)
                if module.bias is not None:
                    nn.init.zeros_(module.bias)

    def train(self, mode: bool = True) -> DenseRegNet:
        super().train(mode)
        if self.freeze_encoder_norm:
            for module in self.encoder.modules():
                if isinstance(module, nn.modules.batchnorm._BatchNorm):
                    module.eval()
        return self

    def forward(self, x: torch.Tensor) -> dict[str, torch.Tensor]:
        """(B, in_channels, H, W) in [0, 1] -> {"direction": (B,3,H,W), "orientation": (B,2,H,W)}."""
        if x.dim() != 4 or x.shape[1] != self.in_channels:
            raise ValueError(
                f"DenseRegNet expects input (B, {self.in_channels}, H, W) "
                f"({'RGB-D' if self.in_channels == 4 else 'RGB' if self.in_channels == 3 else 'channels'}), "
                f"got {tuple(x.shape)}; check model.in_channels against the data's use_depth setting"
            )
        height, width = x.shape[-2:]
        pad_h = (-height) % INPUT_MULTIPLE
        pad_w = (-width) % INPUT_MULTIPLE
        x = (x - self.input_mean) / self.input_std
        if pad_h or pad_w:
            x = F.pad(x, (0, pad_w, 0, pad_h), mode="replicate")
        features = self.encoder(x)
        decoded = self.decoder([features[i] for i in self.feature_positions])
        if self.separate_heads:
            direction = self.direction_head(decoded)
            orientation = self.orientation_head(decoded) if self.orientation_head is not None else None
        else:
            both = self.shared_head(decoded)
            direction = both[:, :3]
            orientation = both[:, 3:5] if self.predict_angle else None
        outputs = {"direction": direction[..., :height, :width]}
        if orientation is not None:
            outputs["orientation"] = orientation[..., :height, :width]
        return outputs


# ----------------------------------------------------------------------------- builder


def _create_dense_regnet(encoder: str, in_channels: int, pretrained: bool | str, separate_heads: bool,
                         predict_angle: bool, pyramid_channels: int, segmentation_channels: int,
                         dropout: float, freeze_encoder_norm: bool = False) -> DenseRegNet:
    for key, value in (("pyramid_channels", pyramid_channels), ("segmentation_channels", segmentation_channels)):
        if not isinstance(value, int) or value < 1:
            raise ModelConfigError(f"model.{key} must be a positive integer, got {value!r}")
    if not 0.0 <= float(dropout) < 1.0:
        raise ModelConfigError(f"model.dropout must be in [0, 1), got {dropout!r}")
    backbone, positions, channels = create_encoder(encoder, in_channels, pretrained)
    return DenseRegNet(backbone, positions, channels, in_channels, bool(separate_heads), bool(predict_angle),
                       pyramid_channels, segmentation_channels, float(dropout), bool(freeze_encoder_norm))


def build_dense_regnet(encoder: str = "convnext_base", in_channels: int = 4, pretrained: bool | str = False,
                       separate_heads: bool = True, predict_angle: bool = True, pyramid_channels: int = 256,
                       segmentation_channels: int = 128, dropout: float = 0.2,
                       freeze_encoder_norm: bool = False) -> DenseRegNet:
    """Build DenseRegNet; the ``_target_`` of every conf/model/*.yaml.

    Args:
        encoder: timm model name; tested ones: `training.models.encoder.ENCODER_VARIANTS`.
        in_channels: 3 for RGB, 4 for RGB-D (depth as 4th channel, early fusion).
        pretrained: False, True (timm hub download) or "offline" (mobilenetv2_100 only,
            torchvision's file, dataset_contract.offline_weights). With pretrained weights the
            extra depth input channel of the stem starts at zero.
        separate_heads: separate direction/orientation heads (paper) or one shared head.
        predict_angle: regress the orientation field at all.
        pyramid_channels, segmentation_channels: FPN widths (paper: 256, 128).
        dropout: Dropout2d probability after the decoder merge (paper: 0.2).
        freeze_encoder_norm: keep the encoder's BatchNorm statistics fixed while training
            (small batches; see :class:`DenseRegNet`).

    Raises:
        ModelConfigError (a ValueError) naming the offending ``model.<key>``.
    """
    return _create_dense_regnet(encoder, in_channels, pretrained, separate_heads, predict_angle,
                                pyramid_channels, segmentation_channels, dropout, freeze_encoder_norm)

