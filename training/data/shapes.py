"""A simulation-free toy dataset: bright convex quadrilaterals ("towels") on noise.

For smoke tests, overfitting checks and benchmarks that need a dataset in the canonical
layout in milliseconds, not a MuJoCo run. Labels follow the ViCoS convention: (x1, y1) is
a corner and (x2, y2) lies outside, on the outward bisector of the two edges.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from dataset_contract.writer import rebuild_index, write_sample


def quadrilateral_labels(corners: np.ndarray, approach_length: float = 20.0) -> np.ndarray:
    """(4, 2) corners of a convex polygon -> (4, 4) rows (x1, y1, x2, y2)."""
    rows = []
    for i, corner in enumerate(corners):
        previous, following = corners[i - 1], corners[(i + 1) % len(corners)]
        inward = (previous - corner) / np.linalg.norm(previous - corner) + \
            (following - corner) / np.linalg.norm(following - corner)
        outward = -inward / max(np.linalg.norm(inward), 1e-9)
        rows.append([*corner, *(corner + approach_length * outward)])
    return np.asarray(rows)


def write_shapes_dataset(root: str | Path, count: int, size: int = 64, seed: int = 0, with_depth: bool = True
                         ) -> Path:
    """Write ``count`` samples of ``size`` x ``size`` pixels; returns the dataset root."""
    import cv2

    root = Path(root)
    rng = np.random.default_rng(seed)
    for i in range(count):
        rgb = rng.integers(0, 90, (size, size, 3), dtype=np.uint8)
        centre = rng.uniform(0.4, 0.6, 2) * size
        radius = rng.uniform(0.22, 0.32) * size
        angles = np.sort((np.arange(4) * np.pi / 2 + rng.uniform(-0.4, 0.4, 4) + rng.uniform(0, 2 * np.pi)) %
                         (2 * np.pi))
        corners = centre + radius * np.column_stack([np.cos(angles), np.sin(angles)])
        cv2.fillPoly(rgb, [np.round(corners).astype(np.int32)], tuple(int(v) for v in rng.integers(160, 255, 3)))
        depth = None
        if with_depth:
            depth = np.full((size, size), 800.0, np.float32)
            mask = np.zeros((size, size), np.uint8)
            cv2.fillPoly(mask, [np.round(corners).astype(np.int32)], 1)
            depth -= 5.0 * mask
        write_sample(root, f"{i:05d}", rgb, quadrilateral_labels(corners), depth_mm=depth, rgb_suffix=".png")
    rebuild_index(root, {"name": "shapes", "generator": "training.data.shapes"})
    return root
