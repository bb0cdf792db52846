"""Faster R-CNN as a method: corners -> fixed-size boxes, torchvision's own losses, box
centres -> corners (see training.models.faster_rcnn and docs/baselines.md).

The image is padded by half a box (plus one pixel) on every side before it reaches the
detector, for training and inference alike: a box centred on a corner at the image edge
then lies inside the padded image, so torchvision never clips it and its centre stays the
corner (a clipped box's centre would move by up to half a box). Decoded points are
shifted back by the pad.

Approach angles: not predicted. torchvision's box head has no place for an extra
regression target without rewriting its RoI heads, and the paper reports only F1 for
this row, so the predictions carry no angles and the orientation error is blank.
"""

from __future__ import annotations

from typing import Any

import torch
import torch.nn.functional as F
from torch import nn

from training.methods.base import Decoded, Method, as_decoded


class DetectorLoss(nn.Module):
    """Sum of the loss dict torchvision's detectors return in training mode (no parameters)."""

    def forward(self, losses: dict[str, torch.Tensor]) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        total = sum(losses.values())
        return total, dict(losses)


def corner_boxes(corners: torch.Tensor, box_size: float, shift: float) -> torch.Tensor:
    """(N, 2) corners -> (N, 4) x1, y1, x2, y2 boxes of side ``box_size`` centred on each,
    moved by ``shift`` pixels (the pad)."""
    centres = corners.reshape(-1, 2).float() + shift
    half = box_size / 2.0
    return torch.cat([centres - half, centres + half], dim=1)


class FasterRCNNMethod(Method):
    """Faster R-CNN on corner boxes.

    Args:
        box_size: side of each corner's box in network-input pixels (must equal the
            model's ``box_size``, whose anchors have that size).
    """

    name = "faster_rcnn"
    predicts_angle = False

    def __init__(self, box_size: int = 60) -> None:
        if box_size < 2:
            raise ValueError(f"method.box_size must be >= 2 pixels, got {box_size}")
        self.box_size = int(box_size)
        self.pad = self.box_size // 2 + 1

    def _padded(self, image: torch.Tensor) -> list[torch.Tensor]:
        return list(F.pad(image, (self.pad,) * 4))

    def training_forward(self, model: nn.Module, loss: nn.Module, image: torch.Tensor,
                         targets: dict[str, torch.Tensor], corners: list[torch.Tensor], angles: list[torch.Tensor]
                         ) -> tuple[torch.Tensor, dict[str, torch.Tensor], dict[str, torch.Tensor]]:
        device = image.device
        boxes = [{"boxes": corner_boxes(c.to(device), self.box_size, self.pad),
                  "labels": torch.ones(c.reshape(-1, 2).shape[0], dtype=torch.int64, device=device)}
                 for c in corners]
        losses = model(self._padded(image), boxes)
        total, parts = loss({k: v.float() for k, v in losses.items()})
        return total, parts, {}

    def detect(self, model: nn.Module, image: torch.Tensor, threshold: float) -> list[Decoded]:
        decoded = []
        for detections in model(self._padded(image)):
            keep = detections["scores"] >= threshold
            boxes, scores = detections["boxes"][keep], detections["scores"][keep]
            points = (boxes[:, :2] + boxes[:, 2:]) / 2.0 - self.pad
            order = torch.argsort(scores, descending=True, stable=True)
            decoded.append(as_decoded(points[order], scores[order], None))
        return decoded

    def log_images(self, writer: Any, batch: dict[str, Any], outputs: dict[str, torch.Tensor], step: int) -> None:
        super().log_images(writer, batch, outputs, step)
