"""Distance gate: scale a localizer's heatmap by how close DenseRegNet says a corner is.

DenseRegNet's direction output has a third channel, log10(R + 1) with R the distance in
pixels to the nearest corner. LocNet and voting read only the two unit-vector channels,
so a patch of cluttered background whose noisy vectors happen to converge scores like a
real corner. On simgen v2 test sets most false detections are such false sinks (more than
70 % lie over 40 px from every corner). The regressor's own distance channel rarely agrees
with them: there it predicts the nearest corner to be far away. The gate multiplies the
heatmap by exp(-strength * max(d - log10(1 + free_px), 0)), where d is the smallest
predicted log-distance within ``window`` pixels of each pixel. A peak whose regressor puts
a corner within ``free_px`` keeps its score; at free_px 2, one it puts 10 px away keeps
exp(-0.56 * strength), 0.10 at strength 4.

On the demo's held-out set (simgen 2.5, 160 images, threshold picked on training images)
the gate at strength 4, window 9 took F1@20px from 50.2 to 55.9: precision 48.6 -> 55.3,
recall 66.1 -> 68.4 (docs/model.md, "Localizers").
"""

from __future__ import annotations

import math

import torch
from torch import nn

from training.localization.peaks import window_max


class DistanceGate(nn.Module):
    """Localizer wrapper: direction (B, 3, H, W) -> gated heatmap (B, 1, H, W).

    Args:
        localizer: the wrapped localizer (reads channels 0 and 1).
        strength: decay per decade of predicted distance beyond ``free_px``; > 0.
        free_px: predicted distance (pixels) under which the heatmap is left as it is.
        window: odd side (pixels) of the neighbourhood whose smallest distance is used,
            so a peak a pixel or two off the regressor's minimum is not penalised.
    """

    def __init__(self, localizer: nn.Module, strength: float = 4.0, free_px: float = 2.0, window: int = 9) -> None:
        super().__init__()
        if not strength > 0:
            raise ValueError(f"distance gate strength must be > 0, got {strength}")
        if free_px < 0:
            raise ValueError(f"distance gate free_px must be >= 0 pixels, got {free_px}")
        if window < 1 or window % 2 == 0:
            raise ValueError(f"distance gate window must be an odd number of pixels >= 1, got {window}")
        self.localizer = localizer
        self.strength = float(strength)
        self.free_px = float(free_px)
        self.window = int(window)

    def gate(self, log_distance: torch.Tensor) -> torch.Tensor:
        """(B, 1, H, W) predicted log10(R + 1) -> (B, 1, H, W) factors in (0, 1]."""
        nearest = -window_max(-log_distance, self.window)  # separable: ~20x cheaper than max_pool2d at 9 px
        excess = (nearest - math.log10(1.0 + self.free_px)).clamp_min(0.0)
        return torch.exp(-self.strength * excess)

    def forward(self, direction: torch.Tensor) -> torch.Tensor:
        if direction.dim() != 4 or direction.shape[1] < 3:
            raise ValueError("the distance gate needs DenseRegNet's full direction output (B, 3, H, W) with the "
                             f"log-distance channel, got {tuple(direction.shape)}")
        return self.localizer(direction[:, :2]) * self.gate(direction[:, 2:3])
