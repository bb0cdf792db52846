"""Map points and angles from an image's own size to the evaluation resolution.

The paper measures distances in images resized to 768x768, so a 20 px tolerance means
the same fraction of the image whatever the camera. Resizing 1920x1080 to 768x768 is
anisotropic (sx = 0.4, sy = 0.711), so an angle cannot be copied: the approach direction
(sin theta, cos theta) (x, y components, ViCoS convention) is scaled like any other
vector and its angle re-taken, exactly as if the outer label point had been resized.
"""

from __future__ import annotations

import numpy as np


def scale_factors(image_size: tuple[int, int], eval_size: tuple[int, int] | None) -> tuple[float, float]:
    """(sx, sy) that take pixels of an image of ``image_size`` = (width, height) to
    ``eval_size`` = (width, height); (1, 1) when ``eval_size`` is None (native size)."""
    if eval_size is None:
        return 1.0, 1.0
    width, height = image_size
    if width <= 0 or height <= 0:
        raise ValueError(f"image size must be positive, got {image_size}")
    return float(eval_size[0]) / float(width), float(eval_size[1]) / float(height)


def scale_points(xy: np.ndarray, sx: float, sy: float) -> np.ndarray:
    """(N, 2) pixel (x, y) -> (N, 2) pixel (x, y) in the evaluation image."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    return xy * np.array([sx, sy])

