"""Statistics of any canonical dataset, synthetic or real, for the dataset card.

Everything is read through dataset_contract, so the real ViCoS Towel Dataset and a
simgen dataset give the same fields and can be compared directly. What needs optional
files degrades gracefully: towel area and width need masks, occlusion reasons and
configuration classes need meta files (synthetic only); without them those fields are
empty rather than wrong.

The targets a synthetic set is checked against come from the real datasets: ViCoS shot
its ten corner configurations equally often (dataset_contract.configurations), which
fixes the distribution of visible corners per image; aRTF and ViCoS fix how wide the
towel is in the frame.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from dataset_contract.configurations import (
    CONFIGURATION_CLASSES,
    CORNER_COUNTS,
    FOLDED_VISIBLE,
    OTHER,
    VICOS_PROPORTIONS,
)
from dataset_contract.reader import Dataset, load_rgb
from simgen.class_balance import balance_target_weights

#: Bins of the approach-angle histogram, degrees in (-180, 180].
ANGLE_BINS_DEG = np.linspace(-180.0, 180.0, 37)

#: Share of samples each configuration class should have in a synthetic set, [low, high]:
#: around ViCoS's 10 % each, and in particular no more than 15 % of the easy flat
#: "4_table" towel, which an unsteered generator produces most often.
CLASS_FRACTION_TARGET = (0.05, 0.15)
#: Mean visible corners per image a synthetic set should have (ViCoS: 2.6).
MEAN_VISIBLE_CORNERS_TARGET = (2.3, 3.0)
#: Percentiles reported for the towel's width in the frame.
WIDTH_PERCENTILES = (5, 25, 50, 75, 95)
#: The real datasets' towel width as a fraction of the frame width (from their papers and
#: images): ViCoS about a fifth, aRTF 17-55 % between its 5th and 95th percentile.
VICOS_TOWEL_WIDTH_FRACTION = 0.2
ARTF_TOWEL_WIDTH_FRACTION_P5_P95 = (0.17, 0.55)


def vicos_visible_corner_histogram() -> dict[int, float]:
    """Fraction of ViCoS images with k visible corners, implied by its ten equally
    frequent classes (4: 3/10, 3: 1/10, 2: 5/10, 1: 1/10)."""
    visible = {name: sum(counts) for name, counts in CORNER_COUNTS.items()} | FOLDED_VISIBLE
    hist: dict[int, float] = {k: 0.0 for k in range(5)}
    for name, share in VICOS_PROPORTIONS.items():
        hist[visible[name]] += share
    return hist


def _check_range(value: float, target: tuple[float, float], style: str) -> str:
    low, high = target
    if value < low:
        return f"MISS: below {low:{style}}"
    if value > high:
        return f"MISS: above {high:{style}}"
    return "ok"


def check_class_fraction(fraction: float) -> str:
    """``"ok"`` or a short, visible miss (``"MISS: below 5%"``) against CLASS_FRACTION_TARGET."""
    return _check_range(fraction, CLASS_FRACTION_TARGET, ".0%")


def check_mean_visible(mean: float) -> str:
    """``"ok"`` or a miss against MEAN_VISIBLE_CORNERS_TARGET."""
    return _check_range(mean, MEAN_VISIBLE_CORNERS_TARGET, "")


def towel_width_fraction(mask: np.ndarray) -> float | None:
    """Width of the mask's bounding box over the image width, or None for an empty mask.

    The bounding box, not the area, because it is what the real datasets' numbers
    describe and what a crumple or fold barely changes: it measures how far the camera is.
    """
    columns = np.flatnonzero(np.asarray(mask).any(axis=0))
    if not columns.size:
        return None
    return float(columns[-1] - columns[0] + 1) / mask.shape[1]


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
    towel_width_fraction: list[float] = field(default_factory=list)  # images with a non-empty mask
    corner_support: Counter = field(default_factory=Counter)  # "on_table" / "on_cloth" / "covered", from meta
    configuration_class: Counter = field(default_factory=Counter)  # meta["configuration"]["class"]
    configuration_targeted: Counter = field(default_factory=Counter)  # target -> samples aiming at it
    configuration_reached: Counter = field(default_factory=Counter)  # target -> samples whose class == target
    configuration_landed: dict[str, Counter] = field(default_factory=dict)  # target -> class -> samples
    retries: list[int] = field(default_factory=list)  # meta["configuration"]["retries"]
    # (seed, configuration index) of every sample with meta: views of one simulated towel share it
    simulated_configurations: set = field(default_factory=set)

    def configuration_summary(self) -> dict[str, Any] | None:
        """Class distribution with its checks, and reached-vs-targeted; None without meta."""
        total = sum(self.configuration_class.values())
        if not total:
            return None
        names = [*CONFIGURATION_CLASSES, *sorted(set(self.configuration_class) - set(CONFIGURATION_CLASSES))]
        fractions = {name: self.configuration_class[name] / total for name in names}
        targeted = sum(self.configuration_targeted.values())
        reached = sum(self.configuration_reached.values())
        return {
            "images": total,
            "class_counts": {name: self.configuration_class[name] for name in names},
            "class_fractions": fractions,
            "class_checks": {name: check_class_fraction(fractions[name]) for name in CONFIGURATION_CLASSES},
            "classes_missing_target": [n for n in CONFIGURATION_CLASSES if check_class_fraction(fractions[n]) != "ok"],
            "targeted": targeted,
            "reached": reached,
            "reached_rate": reached / targeted if targeted else None,
            "reached_by_target": {name: {"targeted": self.configuration_targeted[name],
                                         "reached": self.configuration_reached[name]}
                                  for name in names if self.configuration_targeted[name]},
            "landed_by_target": {name: dict(counts) for name, counts in sorted(self.configuration_landed.items())},
            # aim weights that would even the classes reached out (simgen.class_balance); None
            # unless every class was aimed at
            "balanced_target_weights": balance_target_weights(self.configuration_landed)
            if all(self.configuration_landed.get(n) for n in CONFIGURATION_CLASSES) else None,
            "retries_mean": float(np.mean(self.retries)) if self.retries else None,
            "retries_max": int(max(self.retries)) if self.retries else None,
        }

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
            "simulated_configurations": len(self.simulated_configurations),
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
            # Only synthetic sets (with meta) are held to the target; real ones are the reference.
            "corners_per_image_check": check_mean_visible(float(corners.mean()))
            if corners.size and self.images_with_meta else None,
            "towel_width_fraction_percentiles": {
                str(p): float(v) for p, v in zip(WIDTH_PERCENTILES,
                                                 np.percentile(self.towel_width_fraction, WIDTH_PERCENTILES))}
            if self.towel_width_fraction else None,
            "corner_support_counts": dict(sorted(self.corner_support.items())),
            "configuration": self.configuration_summary(),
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
            width = towel_width_fraction(mask)
            if width is not None:
                stats.towel_width_fraction.append(width)
        meta = sample.load_meta()
        if meta and meta.get("corners"):
            stats.images_with_meta += 1
            views = meta.get("views") or {}
            stats.simulated_configurations.add((meta.get("seed"), views.get("configuration_index", meta.get("index"))))
            for corner in meta["corners"]:
                visible = corner.get("visible", False)
                stats.corner_status["visible" if visible else str(corner.get("hidden_reason") or "hidden")] += 1
                if corner.get("support"):
                    stats.corner_support[str(corner["support"])] += 1
        if meta and isinstance(meta.get("configuration"), dict):
            _add_configuration(stats, meta["configuration"])
    return stats


def _add_configuration(stats: DatasetStats, record: dict[str, Any]) -> None:
    """Count one sample's ``meta["configuration"]`` (class, target, retries)."""
    name = str(record.get("class") or OTHER)
    stats.configuration_class[name] += 1
    target = record.get("target")
    if target:
        stats.configuration_targeted[str(target)] += 1
        stats.configuration_landed.setdefault(str(target), Counter())[name] += 1
        if str(target) == name:
            stats.configuration_reached[str(target)] += 1
    if record.get("retries") is not None:
        stats.retries.append(int(record["retries"]))
