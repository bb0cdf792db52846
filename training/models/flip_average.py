"""Test-time flips: DenseRegNet's fields averaged over mirror images of the input.

The training crops are flipped both ways (and transposed), so the regressor has learned
every mirror image of a towel, yet its errors on one image and on its mirror image are
not the same. Averaging the fields of the mirrored inputs, each mirrored back, cancels
part of those errors: the direction vectors of a noisy patch point different ways in
different mirror images and average out, while those around a true corner agree. The
cost is one network pass per flip.

Measured on the demo's held-out set (simgen 2.6, 160 images, threshold picked on training
images with the same flips), with unit directions: F1@20 65.0 -> 68.3 with 4 flips (shipped
RGB detector v3), 66.1 -> 70.2 (RGB-D v3), 44.9 -> 48.2 (a 401-step demo model), 56.7 -> 58.7
(a 1706-step one); 2 flips (left-right only) 66.1 on RGB v3 (docs/model.md, "Test-time flips").
"""

from __future__ import annotations

import torch
from torch import nn

#: Flip counts and the tensor dims each pass mirrors: none, width (3) and height (2).
FLIP_SETS: dict[int, tuple[tuple[int, ...], ...]] = {
    1: ((),),
    2: ((), (3,)),
    4: ((), (3,), (2,), (2, 3)),
}
#: Output fields and their vector channels: channel 0 is the x (width) component and
#: channel 1 the y component, for the direction (cos, sin) and the orientation (sin theta =
#: dx, cos theta = dy) alike; other channels (the log-distance) are scalars.
VECTOR_FIELDS = ("direction", "orientation")


def check_flips(flips: int) -> int:
    if flips not in FLIP_SETS:
        raise ValueError(f"test_time_flips must be one of {sorted(FLIP_SETS)} (1 = off), got {flips!r}")
    return int(flips)


def mirror_back(field: torch.Tensor, dims: tuple[int, ...]) -> torch.Tensor:
    """A vector field computed on a mirrored image, in the original image's frame."""
    signs = torch.ones(field.shape[1], dtype=field.dtype, device=field.device)
    if 3 in dims:
        signs[0] = -1.0
    if 2 in dims:
        signs[1] = -1.0
    return torch.flip(field, dims) * signs.view(1, -1, 1, 1)


class FlipAveragedRegNet(nn.Module):
    """DenseRegNet wrapper: the mean of its fields over ``flips`` mirror images (2:
    left-right; 4: left-right, up-down and both). Same inputs and outputs as the model."""

    def __init__(self, model: nn.Module, flips: int) -> None:
        super().__init__()
        self.model = model
        self.flips = check_flips(flips)

    def forward(self, x: torch.Tensor) -> dict[str, torch.Tensor]:
        passes = FLIP_SETS[self.flips]
        total: dict[str, torch.Tensor] = {}
        for dims in passes:
            outputs = self.model(torch.flip(x, dims) if dims else x)
            for name, field in outputs.items():
                if name not in VECTOR_FIELDS:
                    raise ValueError(f"test-time flips cannot mirror the model output {name!r}")
                field = mirror_back(field, dims) if dims else field
                total[name] = field if name not in total else total[name] + field
        return {name: field / len(passes) for name, field in total.items()}
