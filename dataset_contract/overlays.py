"""Overlay drawing: ground truth and predictions with approach-angle arrows.

Shared by training (the predict CLI) and evaluation (galleries), so it lives in the
contract. Green: ground-truth corners, the arrow along the approach direction (from
outside the towel to the corner, ViCoS convention). Red (with the score): predicted
corners, their arrow from the predicted angle. Drawn with PIL on a copy; sizes scale with
the image so full-HD and 256x256 images read alike.
"""

from __future__ import annotations

import numpy as np

from dataset_contract.angles import approach_angle
from dataset_contract.predictions import ImagePrediction

GT_COLOUR = (40, 220, 60)
PRED_COLOUR = (235, 40, 40)


def _arrow(draw, corner: np.ndarray, theta: float, length: float, colour, width: int) -> None:
    """An arrow that ends at ``corner`` and points along the approach direction theta."""
    direction = np.array([np.sin(theta), np.cos(theta)])
    tail = corner - length * direction
    draw.line([tuple(tail), tuple(corner)], fill=colour, width=width)
    head = 0.3 * length
    normal = np.array([-direction[1], direction[0]])
    left = corner - head * direction + 0.5 * head * normal
    right = corner - head * direction - 0.5 * head * normal
    draw.polygon([tuple(corner), tuple(left), tuple(right)], fill=colour)


def draw_overlay(rgb: np.ndarray, sample_points: np.ndarray, prediction: ImagePrediction | None = None,
                 arrow_length: float | None = None, show_scores: bool = True) -> np.ndarray:
    """Return a copy of ``rgb`` (H, W, 3) uint8 with labels (N, 4) (x1, y1, x2, y2) and
    the prediction drawn; points in pixels of ``rgb``."""
    from PIL import Image, ImageDraw

    image = Image.fromarray(np.ascontiguousarray(np.asarray(rgb, dtype=np.uint8))).convert("RGB")
    draw = ImageDraw.Draw(image)
    size = max(image.size)
    length = arrow_length if arrow_length is not None else max(12.0, 0.06 * size)
    width = max(1, round(size / 400))
    radius = max(3.0, size / 150)
    points = np.asarray(sample_points, dtype=np.float64).reshape(-1, 4)
    for row, theta in zip(points, approach_angle(points) if len(points) else []):
        corner = row[:2]
        draw.ellipse([*(corner - radius), *(corner + radius)], outline=GT_COLOUR, width=width)
        _arrow(draw, corner, float(theta), length, GT_COLOUR, width)
    if prediction is not None:
        for j, corner in enumerate(prediction.points):
            r = 0.7 * radius
            draw.ellipse([*(corner - r), *(corner + r)], fill=PRED_COLOUR)
            if prediction.angles is not None:
                _arrow(draw, corner, float(prediction.angles[j]), 0.8 * length, PRED_COLOUR, width)
            if show_scores:
                draw.text((corner[0] + r + 1, corner[1] - 3 * r), f"{prediction.scores[j]:.2g}", fill=PRED_COLOUR)
    return np.asarray(image)
