"""Fused CPU kernel for the per-pixel part of target generation (numba).

Why a kernel: after the nearest-corner runs of each row are known (training.targets),
the remaining work is a handful of arithmetic operations per pixel, but written with
tensor operations it becomes a dozen full-image passes (a pixel -> run index map, four
gathers, subtraction, squares, square root, reciprocal, scaling), and at 768x768 those
passes, not the arithmetic, cost most of the time. One loop over the runs writes every
output plane in a single pass, with the run's corner held in registers.

The arithmetic is the tensor version's float32 sequence without fast-math (no
reassociation), so the two agree to float32 rounding (torch may fuse a multiply-add);
the test suite checks that.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True, boundscheck=False)
def fill_row_runs(run_corner: np.ndarray, run_length: np.ndarray, corners_xy: np.ndarray, sin_cos: np.ndarray,
                  direction: np.ndarray, orientation: np.ndarray) -> None:  # pragma: no cover - compiled
    """Write the fields of each row's runs (row-major, runs left to right).

    run_corner, run_length: (H, R) int64 corner index and length of each run (lengths sum
    to W per row; empty runs are skipped). corners_xy (N, 2) and sin_cos (N, 2) float32.
    direction (3, H, W) float32 receives (dx / R, dy / R, R), R the distance in pixels (the
    caller turns R into log10(R + 1) with one vectorised pass); orientation (2, H, W) the
    nearest corner's sin and cos.
    """
    height, runs = run_corner.shape
    tiny = np.float32(1e-6)
    one = np.float32(1.0)
    for y in range(height):
        fy = np.float32(y)
        x = 0
        for r in range(runs):
            length = run_length[y, r]
            if length <= 0:
                continue
            k = run_corner[y, r]
            cx = corners_xy[k, 0]
            dy = corners_xy[k, 1] - fy
            dy2 = dy * dy
            s = sin_cos[k, 0]
            c = sin_cos[k, 1]
            for i in range(x, x + length):
                dx = cx - np.float32(i)
                distance = np.sqrt(dx * dx + dy2)
                scale = one / max(distance, tiny)
                direction[0, y, i] = dx * scale
                direction[1, y, i] = dy * scale
                direction[2, y, i] = distance
                orientation[0, y, i] = s
                orientation[1, y, i] = c
            x += length
