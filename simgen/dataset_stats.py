"""Statistics of any canonical dataset, synthetic or real, for the dataset card.

Everything is read through dataset_contract, so the real ViCoS Towel Dataset and a
simgen dataset give the same fields and can be compared directly. What needs optional
files degrades gracefully: towel area needs masks, occlusion reasons need meta files
(synthetic only); without them those fields are empty rather than wrong.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from dataset_contract.reader import Dataset, load_rgb

#: Bins of the approach-angle histogram, degrees in (-180, 180].
ANGLE_BINS_DEG = np.linspace(-180.0, 180.0, 37)


@dataclass
class DatasetStats:
    """Per-dataset statistics; lists hold one value per image (or per corner for angles)."""

    name: str
    root: str
    num_images: int
    corners_per_image: list[int] = field(default_factory=list)
    angles_deg: list[float] = field(default_factory=list)  # one per visible corner
    image_sizes: Counter = field(default_factory=Counter)  # "WxH" -> count (images read)
    towel_area_px: list[int] = field(default_factory=list)  # images with a mask
    towel_area_fraction: list[float] = field(default_factory=list)
    corner_status: Counter = field(default_factory=Counter)  # "visible" / hidden reason, from meta
    images_with_meta: int = 0
    images_read: int = 0  # images whose files (mask, meta, size) were opened
    tags: dict[str, Counter] = field(default_factory=dict)

    def summary(self) -> dict[str, Any]:
        """JSON-able digest (rates are fractions in [0, 1])."""
        corners = np.asarray(self.corners_per_image, dtype=np.float64)
        hist = Counter(self.corners_per_image)
        total_status = sum(self.corner_status.values())
        area = np.asarray(self.towel_area_fraction, dtype=np.float64)
        angle_hist, _ = np.histogram(self.angles_deg, bins=ANGLE_BINS_DEG)
        return {
            "name": self.name,
            "root": self.root,
            "images": self.num_images,
            "images_read": self.images_read,
            "images_with_meta": self.images_with_meta,
            "image_sizes": dict(self.image_sizes.most_common()),
            "visible_corners": int(corners.sum()) if corners.size else 0,
            "corners_per_image_mean": float(corners.mean()) if corners.size else 0.0,
            "corners_per_image_histogram": {str(k): hist[k] for k in sorted(hist)},
            "angle_histogram_deg": {"bin_edges": ANGLE_BINS_DEG.tolist(), "counts": angle_hist.tolist()},
            "towel_area_px_median": float(np.median(self.towel_area_px)) if self.towel_area_px else None,
            "towel_area_fraction_median": float(np.median(area)) if area.size else None,
            "towel_area_fraction_quartiles": np.percentile(area, [25, 75]).tolist() if area.size else None,
            "corner_status_counts": dict(sorted(self.corner_status.items())),
            "corner_status_rates": {k: v / total_status for k, v in sorted(self.corner_status.items())}
            if total_status else {},
            "tags": {k: dict(sorted(v.items())) for k, v in sorted(self.tags.items())},
        }


def _evenly(count: int | None, total: int) -> set[int]:
    if count is None or count >= total:
        return set(range(total))
    return {int(round(i)) for i in np.linspace(0, total - 1, max(count, 1))}




def collect_stats(dataset: Dataset, name: str, max_images: int | None = None) -> DatasetStats:
    """Statistics of ``dataset``; labels and tags of every image, and masks, meta and
    image sizes of at most ``max_images`` evenly spread images (files are the slow part
    on the real 8,000 full-HD images)."""
    stats = DatasetStats(name=name, root=str(dataset.root), num_images=len(dataset))
    read = _evenly(max_images, len(dataset))
    for i, sample in enumerate(dataset):
        stats.corners_per_image.append(len(sample.points))
        stats.angles_deg.extend(np.degrees(sample.angles).tolist())
        for key, value in sample.tags.items():
            stats.tags.setdefault(key, Counter())[str(value)] += 1
        if i not in read:
            continue
        stats.images_read += 1
        width, height = sample.read_image_size()
        stats.image_sizes[f"{width}x{height}"] += 1
        if sample.mask_path.exists():
            mask = load_rgb(sample.mask_path, mode="L") > 0
            stats.towel_area_px.append(int(mask.sum()))
            stats.towel_area_fraction.append(float(mask.mean()))
        meta = sample.load_meta()
        if meta and meta.get("corners"):
            stats.images_with_meta += 1
            for corner in meta["corners"]:
                visible = corner.get("visible", False)
                stats.corner_status["visible" if visible else str(corner.get("hidden_reason") or "hidden")] += 1
    return stats
