"""Overlay galleries; the drawing itself (draw_overlay) is in dataset_contract.overlays.

Green: ground-truth corners, the arrow along the approach direction (from outside the
towel to the corner, ViCoS convention). Red (with the score): predicted corners, their
arrow from the predicted angle. Drawn with PIL on a copy; sizes scale with the image so
full-HD and 256x256 images read alike.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from dataset_contract.io import atomic_save_image
from dataset_contract.overlays import GT_COLOUR, PRED_COLOUR, draw_overlay  # noqa: F401  (moved to the contract)
from dataset_contract.predictions import ImagePrediction


def pick_evenly(count: int, total: int) -> list[int]:
    """``count`` indices spread evenly over ``range(total)`` (deterministic)."""
    if count <= 0 or total <= 0:
        return []
    return sorted({int(i) for i in np.linspace(0, total - 1, min(count, total)).round()})


def write_gallery(samples: Sequence[Any], predictions: Mapping[str, ImagePrediction], out_dir: str | Path,
                  count: int = 16, columns: int = 4, thumb_width: int = 384,
                  score_threshold: float | None = None) -> list[Path]:
    """Overlays of ``count`` evenly spread samples plus ``gallery.jpg`` tiling them.

    ``samples`` are dataset Samples (they load their own RGB). ``score_threshold`` draws only
    the detections at that operating point (predictions files also hold the weaker candidates
    of the threshold sweep); None draws every prediction. Returns the written paths, the
    gallery last.
    """
    from PIL import Image

    out_dir = Path(out_dir)
    paths, thumbs = [], []
    for index in pick_evenly(count, len(samples)):
        sample = samples[index]
        prediction = predictions.get(sample.key)
        if prediction is not None and score_threshold is not None:
            prediction = prediction.above(score_threshold)
        overlay = draw_overlay(sample.load_rgb(), sample.points, prediction)
        path = out_dir / "overlays" / (sample.key.replace("/", "__").rsplit(".", 1)[0] + ".jpg")
        atomic_save_image(path, overlay, quality=90)
        paths.append(path)
        im = Image.fromarray(overlay)
        thumbs.append(im.resize((thumb_width, max(1, round(im.height * thumb_width / im.width)))))
    if thumbs:
        rows = (len(thumbs) + columns - 1) // columns
        cell_h = max(t.height for t in thumbs)
        sheet = Image.new("RGB", (columns * thumb_width, rows * cell_h), (30, 30, 30))
        for i, thumb in enumerate(thumbs):
            sheet.paste(thumb, ((i % columns) * thumb_width, (i // columns) * cell_h))
        gallery = out_dir / "gallery.jpg"
        atomic_save_image(gallery, np.asarray(sheet), quality=90)
        paths.append(gallery)
    return paths
