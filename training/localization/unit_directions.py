"""Unit directions: rescale DenseRegNet's direction vectors to length 1 before localizing.

The direction field is defined as unit vectors (cos, sin of the angle to the nearest
corner), and LocNet learned its sinks from such fields. The regressor's vectors shrink
where it is unsure (beside corners, across the borders between two corners' regions, in
clutter), and a localizer reading them as they are sees a different field from the one it
was trained on. Rescaling keeps the predicted angles and drops the magnitudes; the
log-distance channel, when present, passes through for the distance gate.

Measured on the demo's held-out set (simgen 2.6, 160 images, threshold picked on training
images), with the same weights: F1@20 63.5 -> 65.0 (shipped RGB detector v3), 64.9 -> 66.1
(RGB-D v3), 44.0 -> 44.9 (a 401-step demo model), 56.8 -> 56.7 (a 1706-step one); with
test-time flips the rescaled average beats the plain one by 2.9-5.5 points
(docs/model.md, "Localizers").
"""

from __future__ import annotations

import torch
from torch import nn

#: Vectors shorter than this stay (nearly) zero instead of pointing somewhere arbitrary.
MIN_LENGTH = 1e-6


def unit_vectors(direction: torch.Tensor) -> torch.Tensor:
    """(B, C >= 2, H, W) -> the same with channels 0 and 1 rescaled to length 1, in the
    input's memory layout.

    Per-channel elementwise steps rather than a norm over the channel axis: on an NHWC field
    that reduction cost 1.3-2.7 ms at 480x256 on this CPU, more than some of LocNet's
    convolutions. Until 25 Dec this function returned an NCHW copy of DenseRegNet's NHWC
    field; LocNet now converts its own input to NHWC (59 -> 35 ms at 480x256, one thread), and
    the copy kept here only spares it that conversion."""
    x, y = direction[:, 0:1], direction[:, 1:2]
    scale = (x * x).addcmul_(y, y).clamp_min_(MIN_LENGTH * MIN_LENGTH).rsqrt_()
    unit = direction.clone()  # torch.preserve_format: an NHWC field stays NHWC
    unit[:, :2] *= scale
    return unit


class UnitDirections(nn.Module):
    """Localizer wrapper: direction (B, 2 or 3, H, W) -> the wrapped localizer's heatmap of
    the unit-length field."""

    def __init__(self, localizer: nn.Module) -> None:
        super().__init__()
        self.localizer = localizer

    def forward(self, direction: torch.Tensor) -> torch.Tensor:
        if direction.dim() != 4 or direction.shape[1] < 2:
            raise ValueError(f"unit directions need a direction field (B, 2 or 3, H, W), got {tuple(direction.shape)}")
        return self.localizer(unit_vectors(direction))
