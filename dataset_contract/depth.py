"""Depth as a network input: the paper's absolute encoding, or height above the table.

Why a second encoding: in the absolute one (metres / 2 m), a towel lying on the table
differs from the table by a few millimetres, about 0.003 of the input range, while a
tilted camera spreads the table itself over a tenth of it. The network then cannot use
depth to tell a towel's corner from the corner of a shadow or of a fold that only looks
like one, and those are most of a small model's false positives. Subtracting the table
plane turns the same readings into height above the table, where a towel layer, a lifted
flap and a clutter object are clearly apart. It needs no camera intrinsics: under a
pinhole camera the inverse depth of a plane is an affine function of the pixel
coordinates, so the table is a robust least-squares fit of 1/z on (u, v, 1).

Both encodings map to [0, 1] so that the model's fixed input normalisation applies:

* ``absolute``: clip(z / max_depth_m, 0, 1), invalid readings filled with the mean of
  the valid ones (the paper's rule, see :func:`dataset_contract.reader.normalise_depth`).
* ``table_height``: 0.5 + h / (2 * TABLE_HEIGHT_RANGE_M), clipped, where h is the height
  above the fitted table along the viewing ray (0.5 is the table, 1.0 is 5 cm or more
  above it); invalid readings count as table level.
"""

from __future__ import annotations

import numpy as np

from dataset_contract.reader import normalise_depth, valid_depth

#: A detector's input modes and their channel counts: colour alone, or colour + encoded depth.
CHANNEL_MODES = {"rgb": 3, "rgbd": 4}

#: The encodings :func:`encode_depth` knows.
DEPTH_ENCODINGS = ("absolute", "table_height")

#: Height above the table (m) that maps to 1.0 in the table_height encoding.
TABLE_HEIGHT_RANGE_M = 0.05

#: Pixels used for the plane fit (a regular subsample), and the inlier bands (mm) of the
#: successive trimmed refits: the first fit also sees the towel and clutter, later ones
#: keep only readings close to the plane found so far.
_FIT_SAMPLES = 12_000
_INLIER_BANDS_MM = (40.0, 10.0, 4.0)


def fit_table_plane(depth_mm: np.ndarray) -> np.ndarray | None:
    """Coefficients (a, b, c) with 1 / z_table(u, v) = a u + b v + c (z in mm), or None
    when fewer than 3 valid readings exist. The fit is least squares on a pixel
    subsample, refitted on the readings within shrinking bands of the current plane."""
    height, width = depth_mm.shape
    stride = max(1, int(np.sqrt(height * width / _FIT_SAMPLES)))
    z = depth_mm[::stride, ::stride].astype(np.float64)
    v, u = np.mgrid[0:height:stride, 0:width:stride]
    keep = valid_depth(z)
    if int(keep.sum()) < 3:
        return None
    design = np.stack([u[keep], v[keep], np.ones(int(keep.sum()))], axis=1)  # float64 (the ones column)
    depth = z[keep]
    coefficients = None
    inliers = np.ones(depth.size, dtype=bool)
    for band in _INLIER_BANDS_MM:
        if int(inliers.sum()) < 3:
            break
        coefficients, *_ = np.linalg.lstsq(design[inliers], 1.0 / depth[inliers], rcond=None)
        plane = 1.0 / np.clip(design @ coefficients, 1e-9, None)
        inliers = np.abs(plane - depth) < band
    return coefficients


def table_height_mm(depth_mm: np.ndarray) -> np.ndarray:
    """(H, W) float32 height above the dominant plane along each pixel's ray, in mm
    (positive: closer to the camera than the table); 0 where the reading is invalid."""
    depth_mm = np.asarray(depth_mm, dtype=np.float32)
    coefficients = fit_table_plane(depth_mm)
    if coefficients is None:
        return np.zeros(depth_mm.shape, dtype=np.float32)
    height, width = depth_mm.shape
    a, b, c = (np.float32(x) for x in coefficients)
    # float32 is plenty here (1/z near 1e-3 carries ~1e-4 mm of rounding) and halves the
    # cost on full-HD frames
    inverse = a * np.arange(width, dtype=np.float32)[None, :] + (b * np.arange(height, dtype=np.float32) + c)[:, None]
    plane = np.reciprocal(np.maximum(inverse, np.float32(1e-9)))
    return np.where(valid_depth(depth_mm), plane - depth_mm, np.float32(0.0))


def encode_depth(depth_mm: np.ndarray, encoding: str = "absolute", max_depth_m: float = 2.0) -> np.ndarray:
    """Raw depth in mm (invalid readings allowed) -> (H, W) float32 network depth in [0, 1]."""
    if encoding == "absolute":
        return normalise_depth(depth_mm, max_depth_m=max_depth_m)
    if encoding == "table_height":
        height_m = table_height_mm(depth_mm) / 1000.0
        return np.clip(0.5 + height_m / (2.0 * TABLE_HEIGHT_RANGE_M), 0.0, 1.0).astype(np.float32)
    raise ValueError(f"depth_encoding must be one of {list(DEPTH_ENCODINGS)}, got {encoding!r}")
