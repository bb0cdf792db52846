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


def write_predictions(path: str | Path, predictions: dict[str, ImagePrediction],
                      meta: dict[str, Any] | None = None) -> None:
    images = {}
    for key, p in predictions.items():
        entry: dict[str, Any] = {"points": p.points.tolist(), "scores": p.scores.tolist()}
        if p.angles is not None:
            entry["angles"] = p.angles.tolist()
        if p.image_size is not None:
            entry["image_size"] = [int(v) for v in p.image_size]
        images[key] = entry
    atomic_write_json(path, {"format": FORMAT, "images": images, "meta": meta or {}}, indent=None)


def read_predictions(path: str | Path) -> dict[str, ImagePrediction]:
    data = read_json(path)
    if not isinstance(data, dict) or not isinstance(data.get("images"), dict):
        raise DatasetError(path, "expected an object with an 'images' mapping (towelgrasp-predictions/1)")
    out = {}
    for key, entry in data["images"].items():
        try:
            out[key] = ImagePrediction(points=entry.get("points", []), scores=entry.get("scores", []),
                                       angles=entry.get("angles"),
                                       image_size=tuple(entry["image_size"]) if entry.get("image_size") else None)
        except (ValueError, TypeError, AttributeError) as exc:
            raise DatasetError(path, f"image {key!r}: {exc}") from None
    return out
