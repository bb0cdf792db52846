"""Convert between the canonical layout and COCO keypoints.

One COCO instance per towel corner, category ``towel_corner`` with keypoints
``["corner", "approach"]``: the corner (x1, y1) with visibility 2 and the approach point
(x2, y2) with visibility 1 (a labelled virtual point; it may lie outside the image).
Each annotation also carries ``"angle"``: theta in radians, ViCoS convention
(:mod:`dataset_contract.angles`), so tools that ignore the second keypoint still get the
orientation. ``bbox`` is a small square (``bbox_size`` px, clipped to the image) centred
on the corner, because COCO tools require one. Images are keyed by ``file_name`` = the
dataset key (RGB path relative to the dataset root); images without corners are kept,
with no annotation, so the round trip is exact.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from dataset_contract.angles import approach_angle, approach_point
from dataset_contract.errors import DatasetError
from dataset_contract.io import atomic_write_json
from dataset_contract.reader import ANNOTATIONS_FILE, Dataset, open_dataset

CATEGORY = {"id": 1, "name": "towel_corner", "supercategory": "cloth",
            "keypoints": ["corner", "approach"], "skeleton": [[2, 1]]}
DEFAULT_BBOX_SIZE_PX = 20.0


def to_coco(dataset: Dataset | str | Path, bbox_size: float = DEFAULT_BBOX_SIZE_PX) -> dict[str, Any]:
    """A COCO keypoints dict for every sample of ``dataset`` (image sizes from headers)."""
    if not isinstance(dataset, Dataset):
        dataset = open_dataset(dataset)
    images, annotations = [], []
    half = bbox_size / 2.0
    for image_id, sample in enumerate(dataset, start=1):
        width, height = sample.read_image_size()
        image: dict[str, Any] = {"id": image_id, "file_name": sample.key, "width": width, "height": height,
                                 "tags": dict(sample.tags)}
        if sample.surface_pitch is not None:
            image["surface_pitch"] = sample.surface_pitch
        images.append(image)
        for x1, y1, x2, y2 in sample.points.tolist():
            left, top = min(max(x1 - half, 0.0), width), min(max(y1 - half, 0.0), height)
            right, bottom = min(max(x1 + half, 0.0), width), min(max(y1 + half, 0.0), height)
            annotations.append({
                "id": len(annotations) + 1, "image_id": image_id, "category_id": CATEGORY["id"],
                "keypoints": [x1, y1, 2, x2, y2, 1], "num_keypoints": 2,
                "bbox": [left, top, right - left, bottom - top], "area": (right - left) * (bottom - top),
                "iscrowd": 0, "angle": float(approach_angle(np.array([x1, y1, x2, y2]))),
            })
    return {"info": {"description": "towel corners (towelgrasp canonical layout)",
                     "angle_convention": "theta = atan2(x1 - x2, y1 - y2), radians"},
            "images": images, "annotations": annotations, "categories": [dict(CATEGORY)]}


def from_coco(coco: Mapping[str, Any] | str | Path) -> dict[str, dict[str, Any]]:
    """Annotation entries ``{file_name: {"points": [[x1, y1, x2, y2], ...]}}`` from COCO.

    Annotation order within an image follows the annotation ids. When the approach
    keypoint is unlabelled (visibility 0), (x2, y2) is rebuilt from ``"angle"``.
    """
    source = str(coco) if not isinstance(coco, Mapping) else "<coco dict>"
    if not isinstance(coco, Mapping):
        from dataset_contract.reader import read_json

        coco = read_json(coco)
    try:
        images = {int(im["id"]): im for im in coco["images"]}
        anns = sorted(coco.get("annotations", []), key=lambda a: int(a["id"]))
    except (KeyError, TypeError, ValueError) as exc:
        raise DatasetError(source, f"not a COCO keypoints file ({exc!r})") from None
    entries: dict[str, dict[str, Any]] = {}
    for im in images.values():
        entry: dict[str, Any] = {"points": []}
        if "surface_pitch" in im:
            entry["surface_pitch"] = im["surface_pitch"]
        entries[im["file_name"]] = entry
    for ann in anns:
        image = images.get(int(ann.get("image_id", -1)))
        kp = ann.get("keypoints")
        if image is None or not isinstance(kp, list) or len(kp) != 6:
            raise DatasetError(source, f"annotation {ann.get('id')}: needs an existing image_id and 6 keypoint values")
        x1, y1, _, x2, y2, v2 = kp
        if v2 == 0:
            if "angle" not in ann:
                raise DatasetError(source, f"annotation {ann['id']}: approach keypoint unlabelled and no 'angle'")
            x2, y2 = approach_point(np.array([x1, y1]), np.array(ann["angle"])).tolist()
        entries[image["file_name"]]["points"].append([x1, y1, x2, y2])
    return entries


def write_annotations(root: str | Path, entries: Mapping[str, Any]) -> Path:
    """Write ``entries`` as ``root/annotations.json`` (keys relative to ``root``), atomically."""
    path = Path(root) / ANNOTATIONS_FILE
    atomic_write_json(path, dict(sorted(entries.items())), indent=None)
    return path
