"""The predictions file: what a detector writes and the evaluator reads.

JSON, one entry per image keyed like annotations.json (RGB path relative to the dataset
root)::

    {"format": "towelgrasp-predictions/1",
     "images": {"<key>": {"points": [[x, y], ...],     # pixels of the original image
                          "scores": [s, ...],          # higher is more confident
                          "angles": [theta, ...],      # radians, ViCoS convention
                          "image_size": [width, height]}},
     "meta": {...}}                                    # free-form provenance

``angles`` may be omitted when a detector predicts no orientation.

Optional 3-D grasp keys (training/grasps3d.py, docs/grasps3d.md), written when a detector
had depth and camera intrinsics; readers that do not know them ignore them::

    "point_m": [[x, y, z] or null, ...],      # per detection, camera frame, metres
    "approach_m": [[x, y, z] or null, ...],   # per detection, unit vector in the table plane
    "point_source": ["depth" | "table_plane" | "none", ...],
    "table_normal": [x, y, z] or null,        # per image, unit, towards the camera
    "table_offset_m": d or null,              # the plane n . X + d = 0
    "intrinsics": {"fx", "fy", "cx", "cy", "width", "height"}

They live in :attr:`ImagePrediction.extra`, which is written and read back as it is.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from dataset_contract.errors import DatasetError
from dataset_contract.io import atomic_write_json
from dataset_contract.reader import read_json

FORMAT = "towelgrasp-predictions/1"

#: The keys of an image entry that :class:`ImagePrediction` holds as fields; any other key
#: of an entry is kept in ``extra``.
CORE_KEYS = ("points", "scores", "angles", "image_size")
#: Optional keys with one value per detection (checked against the number of points).
PER_DETECTION_KEYS = ("point_m", "approach_m", "point_source")


@dataclass
class ImagePrediction:
    points: np.ndarray  # (N, 2) x, y in pixels of the original image
    scores: np.ndarray  # (N,)
    angles: np.ndarray | None = None  # (N,) radians
    image_size: tuple[int, int] | None = None  # (width, height)
    extra: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.points = np.asarray(self.points, dtype=np.float64).reshape(-1, 2)
        self.scores = np.asarray(self.scores, dtype=np.float64).reshape(-1)
        if self.angles is not None:
            self.angles = np.asarray(self.angles, dtype=np.float64).reshape(-1)
        if len(self.scores) != len(self.points) or (self.angles is not None and len(self.angles) != len(self.points)):
            raise ValueError("points, scores and angles must have the same length")
        for key in PER_DETECTION_KEYS:
            if key in self.extra and len(self.extra[key]) != len(self.points):
                raise ValueError(f"{key} must have one entry per point ({len(self.extra[key])} for {len(self.points)})")

    def above(self, threshold: float) -> ImagePrediction:
        """The detections scoring at least ``threshold`` (an operating point), per-detection
        extras kept with them; predictions files hold every candidate so thresholds can be swept."""
        keep = self.scores >= threshold
        extra = {k: (np.asarray(v)[keep].tolist() if k in PER_DETECTION_KEYS else v) for k, v in self.extra.items()}
        return ImagePrediction(points=self.points[keep], scores=self.scores[keep],
                               angles=None if self.angles is None else self.angles[keep],
                               image_size=self.image_size, extra=extra)


def write_predictions(path: str | Path, predictions: dict[str, ImagePrediction],
                      meta: dict[str, Any] | None = None) -> None:
    atomic_write_json(path, predictions_to_json(predictions, meta), indent=None)


def predictions_to_json(predictions: dict[str, ImagePrediction], meta: dict[str, Any] | None = None
                        ) -> dict[str, Any]:
    """The predictions file's JSON object (what :func:`write_predictions` writes)."""
    images = {}
    for key, p in predictions.items():
        entry: dict[str, Any] = {"points": p.points.tolist(), "scores": p.scores.tolist()}
        if p.angles is not None:
            entry["angles"] = p.angles.tolist()
        if p.image_size is not None:
            entry["image_size"] = [int(v) for v in p.image_size]
        entry.update({k: v for k, v in p.extra.items() if k not in CORE_KEYS})
        images[key] = entry
    return {"format": FORMAT, "images": images, "meta": meta or {}}


def read_predictions(path: str | Path) -> dict[str, ImagePrediction]:
    data = read_json(path)
    if not isinstance(data, dict) or not isinstance(data.get("images"), dict):
        raise DatasetError(path, "expected an object with an 'images' mapping (towelgrasp-predictions/1)")
    out = {}
    for key, entry in data["images"].items():
        try:
            out[key] = ImagePrediction(points=entry.get("points", []), scores=entry.get("scores", []),
                                       angles=entry.get("angles"),
                                       image_size=tuple(entry["image_size"]) if entry.get("image_size") else None,
                                       extra={k: v for k, v in entry.items() if k not in CORE_KEYS})
        except (ValueError, TypeError, AttributeError) as exc:
            raise DatasetError(path, f"image {key!r}: {exc}") from None
    return out
