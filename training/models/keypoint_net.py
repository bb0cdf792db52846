"""KeypointNet: a timm encoder, an FPN decoder and named dense heads, for the Table IV
keypoint baselines.

* Cloth keypoints (Lips et al., "Learning Keypoints for Robotic Cloth Manipulation using
  Synthetic Data", 2024): a ConvNeXt encoder with a U-Net-style decoder regressing
  Gaussian corner heatmaps at full resolution. We use the repository's FPN decoder (the
  same one DenseRegNet uses), which the issue allows, so the comparison with CeDiRNet
  differs only in what is regressed and how it is decoded.
* CenterNet (Zhou et al., "Objects as Points", 2019): a heatmap, a sub-pixel offset and
  (here) the approach angle at output stride 4, without the final upsampling.

Input: (B, in_channels, H, W) in [0, 1] (RGB, optionally depth as a 4th channel), any
H, W (padded to a multiple of 32 and cropped back). Outputs: {head name: (B, C, H/s, W/s)}
with s = 1 (``upsample=True``) or 4.
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn

from training.models.dense_regnet import (
    DECODER_STRIDE,
    DEPTH_MEAN,
    DEPTH_STD,
    IMAGENET_MEAN,
    IMAGENET_STD,
    INPUT_MULTIPLE,
    ConvNormReLU,
    FPNDecoder,
)
from training.models.encoder import ModelConfigError, create_encoder

#: Initial heatmap logit: sigmoid(-2.19) = 0.1, the usual focal-loss prior, so the first
#: steps are not dominated by the (overwhelmingly many) background pixels.
HEATMAP_PRIOR_LOGIT = -math.log((1 - 0.1) / 0.1)

# ----------------------------------------------------------------------------- heads


class KeypointHead(nn.Sequential):
    """Conv3x3 -> GroupNorm -> ReLU [-> bilinear x4] -> Conv3x3 to ``out_channels``, or with
    ``upsample_logits`` the output convolution at stride 4 and its outputs upsampled.

    Why the second order: a 3x3 convolution on bilinearly upsampled features sees less than
    one stride-4 cell, so it acts on each cell's features alone; at stride 4 it sees its
    neighbours (as CenterNet's head does) and the upsampling still gives full resolution."""

    def __init__(self, in_channels: int, hidden_channels: int, out_channels: int, upsample: bool,
                 upsample_logits: bool = False) -> None:
        layers: list[nn.Module] = [ConvNormReLU(in_channels, hidden_channels)]
        output = nn.Conv2d(hidden_channels, out_channels, 3, padding=1)
        upsampling = nn.Upsample(scale_factor=DECODER_STRIDE, mode="bilinear", align_corners=False)
        if upsample and upsample_logits:
            layers += [output, upsampling]
        elif upsample:
            layers += [upsampling, output]
        else:
            layers.append(output)
        super().__init__(*layers)

    @property
    def output_conv(self) -> nn.Conv2d:
        """The convolution that produces the head's outputs (its bias holds the prior)."""
        return next(m for m in reversed(self) if isinstance(m, nn.Conv2d))


# ----------------------------------------------------------------------------- model


class KeypointNet(nn.Module):
    """Encoder + FPN decoder + one head per entry of ``heads`` ({name: channels}).

    The ``heatmap`` head's bias starts at :data:`HEATMAP_PRIOR_LOGIT`; its output is a
    logit (the losses and decoders apply the sigmoid)."""

    def __init__(self, encoder: nn.Module, feature_positions: list[int], encoder_channels: list[int],
                 in_channels: int, heads: dict[str, int], upsample: bool, pyramid_channels: int,
                 segmentation_channels: int, dropout: float, upsample_logits: bool = False) -> None:
        super().__init__()
        self.encoder = encoder
        self.feature_positions = list(feature_positions)
        self.in_channels = in_channels
        self.output_stride = 1 if upsample else DECODER_STRIDE
        self.decoder = FPNDecoder(encoder_channels, [4, 8, 16, 32], pyramid_channels, segmentation_channels, dropout)
        hidden = max(segmentation_channels // 2, 1)
        self.heads = nn.ModuleDict({name: KeypointHead(segmentation_channels, hidden, channels, upsample,
                                                       upsample_logits)
                                    for name, channels in heads.items()})
        mean = list(IMAGENET_MEAN) + [DEPTH_MEAN] * max(in_channels - 3, 0)
        std = list(IMAGENET_STD) + [DEPTH_STD] * max(in_channels - 3, 0)
        self.register_buffer("input_mean", torch.tensor(mean[:in_channels]).view(1, -1, 1, 1), persistent=False)
        self.register_buffer("input_std", torch.tensor(std[:in_channels]).view(1, -1, 1, 1), persistent=False)
        for module in [*self.decoder.modules(), *self.heads.modules()]:
            if isinstance(module, nn.Conv2d):
                nn.init.xavier_normal_(module.weight, gain=0.1)
                if module.bias is not None:
                    nn.init.zeros_(module.bias)
        if "heatmap" in self.heads:
            nn.init.constant_(self.heads["heatmap"].output_conv.bias, HEATMAP_PRIOR_LOGIT)

    def forward(self, x: torch.Tensor) -> dict[str, torch.Tensor]:
        """(B, in_channels, H, W) in [0, 1] -> {name: (B, C, ceil(H / s), ceil(W / s))}."""
        if x.dim() != 4 or x.shape[1] != self.in_channels:
            raise ValueError(f"KeypointNet expects input (B, {self.in_channels}, H, W), got {tuple(x.shape)}; "
                             "check model.in_channels against data.channels")
        height, width = x.shape[-2:]
        x = (x - self.input_mean) / self.input_std
        pad_h, pad_w = (-height) % INPUT_MULTIPLE, (-width) % INPUT_MULTIPLE
        if pad_h or pad_w:
            x = F.pad(x, (0, pad_w, 0, pad_h), mode="replicate")
        features = self.encoder(x)
        decoded = self.decoder([features[i] for i in self.feature_positions])
        out_h, out_w = -(-height // self.output_stride), -(-width // self.output_stride)
        return {name: head(decoded)[..., :out_h, :out_w] for name, head in self.heads.items()}


# ----------------------------------------------------------------------------- builder


def _create_keypoint_net(encoder: str, in_channels: int, pretrained: bool | str, heads: dict[str, int],
                         upsample: bool, pyramid_channels: int, segmentation_channels: int,
                         dropout: float, upsample_logits: bool = False) -> KeypointNet:
    if not heads or any(not isinstance(c, int) or c < 1 for c in heads.values()):
        raise ModelConfigError(f"model.heads must map head names to positive channel counts, got {heads!r}")
    if "heatmap" not in heads or heads["heatmap"] != 1:
        raise ModelConfigError(f"model.heads needs a 1-channel 'heatmap' head, got {heads!r}")
    if not 0.0 <= float(dropout) < 1.0:
        raise ModelConfigError(f"model.dropout must be in [0, 1), got {dropout!r}")
    backbone, positions, channels = create_encoder(encoder, in_channels, pretrained)
    return KeypointNet(backbone, positions, channels, in_channels, dict(heads), bool(upsample), int(pyramid_channels),
                       int(segmentation_channels), float(dropout), bool(upsample_logits))


def build_keypoint_net(encoder: str = "convnext_base", in_channels: int = 3, pretrained: bool | str = False,
                       heads: dict[str, int] | None = None, upsample: bool = True, pyramid_channels: int = 256,
                       segmentation_channels: int = 128, dropout: float = 0.0,
                       upsample_logits: bool = False) -> KeypointNet:
    """Build KeypointNet; the ``_target_`` of conf/model/heatmap_*.yaml and centernet_*.yaml.

    Args:
        encoder: timm model name (any ``features_only`` backbone with strides 4-32).
        in_channels: 3 (RGB) or 4 (RGB-D, depth as a 4th channel starting at zero weight).
        pretrained: False, True (timm hub) or "offline" (mobilenetv2_100 only).
        heads: {name: channels}; default {"heatmap": 1, "angle": 2} (angle = sin, cos).
        upsample: True: heads at full resolution (cloth keypoints); False: stride 4 (CenterNet).
        pyramid_channels, segmentation_channels, dropout: FPN decoder widths and dropout.
        upsample_logits: with ``upsample``, run the heads' output convolutions at stride 4
            and upsample their outputs (:class:`KeypointHead`), instead of the reverse.
    """
    heads = {"heatmap": 1, "angle": 2} if heads is None else {str(k): v for k, v in dict(heads).items()}
    return _create_keypoint_net(encoder, in_channels, pretrained, heads, upsample, pyramid_channels,
                                segmentation_channels, dropout, upsample_logits)


# ----------------------------------------------------------------------------- variants (plain data)

#: Shipped configurations (conf/model/heatmap_*.yaml, centernet_*.yaml).
KEYPOINT_VARIANTS: dict[str, dict] = {
    # Lips et al. use ConvNeXt; the paper's Table IV row names ConvNeXt-B.
    "convnext_base": dict(encoder="convnext_base", pretrained=True, pyramid_channels=256, segmentation_channels=128),
    # CPU scale: the only encoder with offline ImageNet weights here.
    "mobilenetv2_100": dict(encoder="mobilenetv2_100", pretrained="offline", pyramid_channels=128,
                            segmentation_channels=64),
    # Unit tests: timm's 0.2 M-parameter test ConvNeXt.
    "tiny": dict(encoder="test_convnext", pretrained=False, pyramid_channels=32, segmentation_channels=32),
}
