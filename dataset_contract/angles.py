"""The angle-of-approach convention, kept in exactly one place.

A ViCoS label is (x1, y1, x2, y2): (x1, y1) is the visible corner and (x2, y2) a point
outside the towel on the outward bisector of the two edges meeting at the corner. The
gripper approaches from (x2, y2) towards (x1, y1), and the dataset's angle is

    theta = atan2(x1 - x2, y1 - y2)        (x-difference first, image pixels, y down)

so sin(theta) is the x-component and cos(theta) the y-component of the unit vector that
points from the outside point to the corner. Angles are radians unless a name says
degrees.
"""

from __future__ import annotations

import numpy as np

#: Distance in pixels at which :func:`approach_point` places the outer point when a
#: writer has only an angle (synthetic data, COCO import).
DEFAULT_APPROACH_LENGTH_PX = 30.0


def approach_angle(points: np.ndarray) -> np.ndarray:
    """Angle-of-approach theta (radians, in (-pi, pi]) for rows (x1, y1, x2, y2).

    Accepts shape (4,) or (N, 4) and returns a scalar array or shape (N,).
    """
    p = np.asarray(points, dtype=np.float64)
    return np.arctan2(p[..., 0] - p[..., 2], p[..., 1] - p[..., 3])


def approach_point(corner_xy: np.ndarray, theta: np.ndarray,
                   length: float = DEFAULT_APPROACH_LENGTH_PX) -> np.ndarray:
    """The outer point (x2, y2) that encodes ``theta`` for a corner (x1, y1).

    Inverse of :func:`approach_angle`: ``approach_angle(hstack(c, approach_point(c, t)))``
    returns ``t``. Shapes: corner (..., 2), theta (...,) -> (..., 2).
    """
    c = np.asarray(corner_xy, dtype=np.float64)
    t = np.asarray(theta, dtype=np.float64)
    return np.stack([c[..., 0] - length * np.sin(t), c[..., 1] - length * np.cos(t)], axis=-1)


def scale_angles(theta: np.ndarray, sx: float, sy: float) -> np.ndarray:
    """Angles (radians) after the image is scaled by sx in x and sy in y.

    The approach vector (sin theta, cos theta) scales with the image, so
    theta' = atan2(sx sin(theta), sy cos(theta)); the identity when sx == sy. Used
    wherever labels or predictions move between resolutions (training, evaluation).
    """
    theta = np.asarray(theta, dtype=np.float64)
    if sx == sy:
        return theta
    return np.arctan2(sx * np.sin(theta), sy * np.cos(theta))


def angle_difference_deg(a_deg: np.ndarray, b_deg: np.ndarray) -> np.ndarray:
    """Unsigned wrapped difference min(|d|, 360 - |d|) in degrees, in [0, 180]."""
    d = np.abs(np.asarray(a_deg, dtype=np.float64) - np.asarray(b_deg, dtype=np.float64)) % 360.0
    return np.minimum(d, 360.0 - d)
