"""Export to the CeDiRNet-MuJoCo layout: flat folders and ``gt_points_vectors/*.npy``.

Layout written under ``OUT``::

    OUT/rgb/<stem>.<ext>                 the image (hard link when possible, else a copy)
    OUT/depth/<stem>.npy                 the depth in millimetres, when the source has it
    OUT/gt_points_vectors/<stem>.npy     float32 (N, 4) rows (x, y, sin, cos)
    OUT/index.json                       {"<stem>": "<canonical key>"} to map back

``<stem>`` is the canonical key without ``rgb/`` and the suffix, with ``/`` replaced by
``__`` (``bg=white_desk__cloth=big_towel__image_0000_view3_ls5_camera0``), because the
real dataset repeats image names across cloth folders.

(x, y) is the corner in pixels of the image. (sin, cos) encode a unit vector by its x
and y components. ``convention="outward"`` (default) stores the direction from the
corner out to the approach point, phi = atan2(x2 - x1, y2 - y1) = theta + pi: the
reference loader turns its synthetic angles by 180 degrees to reach the ViCoS
convention, so its synthetic files hold the outward angle (inferred from that loader,
not documented upstream). ``convention="vicos"`` stores theta itself (gripper towards
corner, :mod:`dataset_contract.angles`).
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import numpy as np

from dataset_contract.angles import approach_angle, approach_point
from dataset_contract.io import atomic_save_npy, atomic_write_json
from dataset_contract.reader import Dataset, open_dataset, read_json

CONVENTIONS = ("outward", "vicos")


def flat_stem(key: str) -> str:
    """Canonical key -> a file stem unique across the dataset."""
    parts = [p for p in key.split("/") if p != "rgb"]
    parts[-1] = Path(parts[-1]).stem
    return "__".join(parts)


def points_to_vectors(points: np.ndarray, convention: str = "outward") -> np.ndarray:
    """(N, 4) canonical rows (x1, y1, x2, y2) -> (N, 4) rows (x, y, sin, cos), float64."""
    if convention not in CONVENTIONS:
        raise ValueError(f"convention must be one of {CONVENTIONS}, got {convention!r}")
    points = np.asarray(points, dtype=np.float64).reshape(-1, 4)
    theta = approach_angle(points) if len(points) else np.zeros(0)
    if convention == "outward":
        theta = theta + np.pi
    return np.column_stack([points[:, 0], points[:, 1], np.sin(theta), np.cos(theta)])


def vectors_to_points(vectors: np.ndarray, convention: str = "outward",
                      length: float | None = None) -> np.ndarray:
    """Inverse of :func:`points_to_vectors`, the approach point placed ``length`` px out
    (default :data:`dataset_contract.angles.DEFAULT_APPROACH_LENGTH_PX`)."""
    from dataset_contract.angles import DEFAULT_APPROACH_LENGTH_PX

    if convention not in CONVENTIONS:
        raise ValueError(f"convention must be one of {CONVENTIONS}, got {convention!r}")
    v = np.asarray(vectors, dtype=np.float64).reshape(-1, 4)
    theta = np.arctan2(v[:, 2], v[:, 3])
    if convention == "outward":
        theta = theta - np.pi
    outer = approach_point(v[:, :2], theta, DEFAULT_APPROACH_LENGTH_PX if length is None else length)
    return np.hstack([v[:, :2], outer.reshape(-1, 2)])


def _link_or_copy(src: Path, dst: Path) -> None:
    dst.parent.mkdir(parents=True, exist_ok=True)
    if dst.exists():
        dst.unlink()
    try:
        os.link(src, dst)
    except OSError:
        shutil.copy2(src, dst)


def export_cedirnet_mujoco(dataset: Dataset | str | Path, out: str | Path, convention: str = "outward",
                           link: bool = True) -> int:
    """Write ``dataset`` in the CeDiRNet-MuJoCo layout under ``out``; returns the sample count."""
    if not isinstance(dataset, Dataset):
        dataset = open_dataset(dataset)
    out = Path(out)
    index: dict[str, str] = {}
    for sample in dataset:
        stem = flat_stem(sample.key)
        if stem in index:
            raise ValueError(f"two keys map to the stem {stem!r}: {index[stem]!r} and {sample.key!r}")
        index[stem] = sample.key
        copy = _link_or_copy if link else lambda s, d: (d.parent.mkdir(parents=True, exist_ok=True),
                                                          shutil.copy2(s, d))
        copy(sample.rgb_path, out / "rgb" / (stem + sample.rgb_path.suffix))
        if sample.depth_path.exists():
            copy(sample.depth_path, out / "depth" / (stem + ".npy"))
        atomic_save_npy(out / "gt_points_vectors" / (stem + ".npy"),
                        points_to_vectors(sample.points, convention).astype(np.float32))
    atomic_write_json(out / "index.json", {"convention": convention, "stems": index})
    return len(index)


def read_cedirnet_mujoco(root: str | Path) -> dict[str, np.ndarray]:
    """``{canonical key: (N, 4) (x, y, sin, cos)}`` from an exported folder."""
    root = Path(root)
    index = read_json(root / "index.json")
    return {key: np.load(root / "gt_points_vectors" / f"{stem}.npy").reshape(-1, 4)
            for stem, key in index["stems"].items()}
