"""``python -m simgen.card DATASET [compare=OTHER] [out=DIR]``: a dataset card.

Writes card.md (tables and plots, readable on GitHub), card.json (the statistics of
:mod:`simgen.dataset_stats`), PNG plots and a contact sheet per dataset. It works on
any dataset in the canonical layout, the real ViCoS Towel Dataset included, so a
synthetic set can be put beside the real one: every plot overlays both datasets as
fractions (not counts), and every table has one column per dataset.

The synthetic set is checked against the real datasets' targets (configuration classes,
visible corners per image, towel width in the frame), with misses flagged. ``compare=``
may also be a plain folder of unlabelled photos; with either kind the card measures the
domain gap between the two image sets (KID, :mod:`simgen.domain_gap`), or says in one
line why it could not (torch not installed, say).
"""

from __future__ import annotations

import json
import logging
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from dataset_contract.configurations import CONFIGURATION_CLASSES, DESCRIPTIONS, OTHER, VICOS_PROPORTIONS
from dataset_contract.errors import DatasetError
from dataset_contract.io import atomic_write_bytes, atomic_write_json
from dataset_contract.reader import Dataset, annotation_files, open_dataset
from simgen import domain_gap
from simgen.contact_sheet import pick_evenly, write_contact_sheet
from simgen.dataset_stats import (
    ANGLE_BINS_DEG,
    ARTF_TOWEL_WIDTH_FRACTION_P5_P95,
    CLASS_FRACTION_TARGET,
    MEAN_VISIBLE_CORNERS_TARGET,
    VICOS_TOWEL_WIDTH_FRACTION,
    WIDTH_PERCENTILES,
    DatasetStats,
    collect_stats,
    vicos_visible_corner_histogram,
)

log = logging.getLogger(__name__)

_COLOURS = ("tab:blue", "tab:orange")
#: Tags with more values than this are plotted as their most common values only.
_MAX_TAG_VALUES = 25


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> str:
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    _pyplot().close(fig)
    return path.name


def _grouped_bars(ax, categories: list[str], series: Sequence[tuple[str, list[float]]]) -> None:
    width = 0.8 / max(len(series), 1)
    x = np.arange(len(categories))
    for k, (label, values) in enumerate(series):
        ax.bar(x + (k - (len(series) - 1) / 2) * width, values, width, label=label, color=_COLOURS[k % 2])
    ax.set_xticks(x, categories, rotation=45 if max((len(c) for c in categories), default=0) > 6 else 0,
                  ha="right" if max((len(c) for c in categories), default=0) > 6 else "center")
    if len(series) > 1:
        ax.legend()


def plot_corners_per_image(stats: Sequence[DatasetStats], path: Path) -> str:
    plt = _pyplot()
    top = max([4, *[max(s.corners_per_image, default=0) for s in stats]])
    cats = [str(k) for k in range(top + 1)]
    series = []
    for s in stats:
        counts = np.bincount(np.asarray(s.corners_per_image, dtype=int), minlength=top + 1)
        series.append((s.name, (counts / max(len(s.corners_per_image), 1)).tolist()))
    fig, ax = plt.subplots(figsize=(6, 3.5))
    _grouped_bars(ax, cats, series)
    vicos = vicos_visible_corner_histogram()
    ax.scatter(range(top + 1), [vicos.get(k, 0.0) for k in range(top + 1)], marker="_", s=600, linewidths=2.5,
               color="black", zorder=3, label="ViCoS (10 classes x 10 %)")
    ax.legend(fontsize=8)
    ax.set_xlabel("visible corners per image")
    ax.set_ylabel("fraction of images")
    return _save(fig, path)


def plot_configuration_classes(summaries: Sequence[dict[str, Any]], path: Path) -> str | None:
    """Class fractions per dataset with meta, the ViCoS 10 % line and the target band."""
    with_classes = [s for s in summaries if s.get("configuration")]
    if not with_classes:
        return None
    plt = _pyplot()
    cats = list(CONFIGURATION_CLASSES)
    if any(s["configuration"]["class_counts"].get(OTHER) for s in with_classes):
        cats.append(OTHER)
    series = [(s["name"], [s["configuration"]["class_fractions"].get(c, 0.0) for c in cats]) for s in with_classes]
    fig, ax = plt.subplots(figsize=(8, 3.8))
    low, high = CLASS_FRACTION_TARGET
    ax.axhspan(low, high, color="tab:green", alpha=0.12, label=f"target {low:.0%}-{high:.0%}")
    ax.axhline(VICOS_PROPORTIONS[cats[0]], color="black", linewidth=1, linestyle="--", label="ViCoS 10 %")
    _grouped_bars(ax, cats, series)
    ax.legend(fontsize=8)
    ax.set_ylabel("fraction of samples")
    return _save(fig, path)


def plot_towel_width(stats: Sequence[DatasetStats], path: Path) -> str | None:
    """Histogram of the towel's bounding-box width over the frame width, with the real
    datasets' figures drawn in (ViCoS about a fifth; aRTF's 5th-95th percentile band)."""
    with_width = [(k, s) for k, s in enumerate(stats) if s.towel_width_fraction]
    if not with_width:
        return None
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 3.5))
    low, high = ARTF_TOWEL_WIDTH_FRACTION_P5_P95
    ax.axvspan(low, high, color="tab:green", alpha=0.12, label=f"aRTF 5th-95th pct {low:.0%}-{high:.0%}")
    ax.axvline(VICOS_TOWEL_WIDTH_FRACTION, color="black", linestyle="--", linewidth=1, label="ViCoS ~1/5")
    bins = np.linspace(0.0, 1.0, 41)
    for k, s in with_width:
        ax.hist(s.towel_width_fraction, bins=bins, density=True, histtype="step", linewidth=2, label=s.name,
                color=_COLOURS[k % 2])
    ax.set_xlabel("towel width (mask bounding box) / frame width")
    ax.set_ylabel("density")
    ax.set_xlim(0, 1)
    ax.legend(fontsize=8)
    return _save(fig, path)


def plot_angles(stats: Sequence[DatasetStats], path: Path) -> str:
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 3.5))
    for k, s in enumerate(stats):
        if s.angles_deg:
            ax.hist(s.angles_deg, bins=ANGLE_BINS_DEG, density=True, histtype="step", linewidth=2,
                    label=s.name, color=_COLOURS[k % 2])
    ax.set_xlabel("approach angle theta [deg] (ViCoS convention)")
    ax.set_ylabel("density")
    ax.set_xlim(-180, 180)
    if len(stats) > 1:
        ax.legend()
    return _save(fig, path)


def plot_towel_area(stats: Sequence[DatasetStats], path: Path) -> str | None:
    with_area = [(k, s) for k, s in enumerate(stats) if s.towel_area_fraction]
    if not with_area:
        return None
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 3.5))
    bins = np.linspace(0.0, max(max(s.towel_area_fraction) for _, s in with_area) * 1.05 + 1e-6, 30)
    for k, s in with_area:
        ax.hist(s.towel_area_fraction, bins=bins, density=True, histtype="step", linewidth=2, label=s.name,
                color=_COLOURS[k % 2])
    ax.set_xlabel("towel area (fraction of the image, from masks)")
    ax.set_ylabel("density")
    if len(stats) > 1:
        ax.legend()
    return _save(fig, path)


def plot_corner_status(stats: Sequence[DatasetStats], path: Path) -> str | None:
    with_meta = [s for s in stats if s.corner_status]
    if not with_meta:
        return None
    plt = _pyplot()
    cats = sorted({k for s in with_meta for k in s.corner_status})
    series = [(s.name, [s.corner_status[c] / sum(s.corner_status.values()) for c in cats]) for s in with_meta]
    fig, ax = plt.subplots(figsize=(6, 3.5))
    _grouped_bars(ax, cats, series)
    ax.set_ylabel("fraction of all towel corners")
    return _save(fig, path)


def plot_tag(stats: Sequence[DatasetStats], tag: str, path: Path) -> str:
    plt = _pyplot()
    merged: dict[str, int] = {}
    for s in stats:
        for value, count in s.tags.get(tag, {}).items():
            merged[value] = merged.get(value, 0) + count
    cats = sorted(merged, key=lambda v: (-merged[v], v))[:_MAX_TAG_VALUES]
    series = []
    for s in stats:
        counts = s.tags.get(tag, {})
        total = max(sum(counts.values()), 1)
        series.append((s.name, [counts.get(c, 0) / total for c in cats]))
    fig, ax = plt.subplots(figsize=(max(6, 0.35 * len(cats) + 2), 3.8))
    _grouped_bars(ax, cats, series)
    ax.set_title(tag)
    ax.set_ylabel("fraction of images")
    return _save(fig, path)


def _fmt(value: Any) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.0f}" if abs(value) >= 100 else f"{value:.3g}"
    return str(value)


def _table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(_fmt(v) for v in row) + " |" for row in rows]
    return lines


def _flag(check: str | None) -> str:
    """A check result for a table cell; misses in bold so they stand out on GitHub."""
    if check is None:
        return "-"
    return check if check == "ok" else f"**{check}**"


def _count_share(count: int, total: int) -> str:
    return f"{count} ({count / total:.1%})" if total else "-"


def _configuration_section(summaries: Sequence[dict[str, Any]], plot: str | None) -> list[str]:
    """Class distribution vs ViCoS and the targets; reached vs targeted; retries. Datasets
    without configuration meta (the real ones) show their ``configuration`` tag counts."""
    low, high = CLASS_FRACTION_TARGET
    lines = ["## Configuration classes", "",
             "The ten ViCoS corner configurations (dataset_contract/configurations.py), from each sample's "
             f"`meta.json` `configuration` record. ViCoS shot each one equally often (10 %); the target for a "
             f"synthetic set is {low:.0%}-{high:.0%} for every class (so the flat `4_table` towel at most "
             f"{high:.0%}). Misses are in bold.", ""]
    with_meta = [s for s in summaries if s.get("configuration")]
    if with_meta:
        header = ["class", "description", "ViCoS"]
        for s in with_meta:
            header += [f"{s['name']} samples", f"{s['name']} check", f"{s['name']} reached when targeted"]
        names = list(CONFIGURATION_CLASSES)
        if any(s["configuration"]["class_counts"].get(OTHER) for s in with_meta):
            names.append(OTHER)
        rows = []
        for name in names:
            row: list[Any] = [f"`{name}`", DESCRIPTIONS.get(name, ""), f"{VICOS_PROPORTIONS.get(name, 0.0):.0%}"]
            for s in with_meta:
                c = s["configuration"]
                by_target = c["reached_by_target"].get(name)
                row += [_count_share(c["class_counts"].get(name, 0), c["images"]), _flag(c["class_checks"].get(name)),
                        f"{by_target['reached']}/{by_target['targeted']} "
                        f"({by_target['reached'] / by_target['targeted']:.0%})" if by_target else "-"]
            rows.append(row)
        lines += _table(header, rows) + [""]
        overview = [
            ["samples with a configuration record", *[s["configuration"]["images"] for s in with_meta]],
            ["class reached == class targeted", *[
                f"{s['configuration']['reached']}/{s['configuration']['targeted']} "
                f"({s['configuration']['reached_rate']:.1%})" if s["configuration"]["targeted"] else "no targets"
                for s in with_meta]],
            ["retries per sample, mean (max)", *[
                f"{s['configuration']['retries_mean']:.2f} ({s['configuration']['retries_max']})"
                if s["configuration"]["retries_mean"] is not None else "-" for s in with_meta]],
            ["classes off target", *[", ".join(s["configuration"]["classes_missing_target"]) or "none"
                                     for s in with_meta]],
        ]
        lines += _table(["", *[s["name"] for s in with_meta]], overview) + [""]
        for s in with_meta:
            weights = s["configuration"].get("balanced_target_weights")
            if weights:
                aim = ", ".join(f"{name}: {w:.2f}" for name, w in weights.items())
                lines += [f"Aim weights under which the ten classes of `{s['name']}` would be reached equally "
                          "often, from where the samples aimed at each class landed (simgen.class_balance; "
                          "with a few hundred samples, move part of the way from the weights used): "
                          f"`crumple.target_classes={{{aim}}}`", ""]
        if plot:
            lines += [f"![configuration classes]({plot})", ""]
    tagged = [s for s in summaries if not s.get("configuration") and s["tags"].get("configuration")]
    if tagged:
        values = sorted({v for s in tagged for v in s["tags"]["configuration"]},
                        key=lambda v: (not v.isdigit(), int(v) if v.isdigit() else 0, v))
        rows = [[v, *[_count_share(s["tags"]["configuration"].get(v, 0), s["images"]) for s in tagged]]
                for v in values]
        lines += [f"Without configuration records ({', '.join(s['name'] for s in tagged)}): counts per "
                  "`configuration` tag from the file names (ViCoS: view number // 2). Which of the ten classes "
                  "each number is is not known, so these rows are not matched to the table above.", "",
                  *_table(["configuration tag", *[s["name"] for s in tagged]], rows), ""]
    if not with_meta and not tagged:
        lines += ["No configuration records or tags in these datasets.", ""]
    return lines


def _corners_section(summaries: Sequence[dict[str, Any]], plot: str) -> list[str]:
    """Visible corners per image beside the distribution ViCoS's ten classes imply."""
    names = [s["name"] for s in summaries]
    vicos = vicos_visible_corner_histogram()
    cats = sorted({int(k) for s in summaries for k in s["corners_per_image_histogram"]} | set(vicos))
    rows = [[c, *[f"{s['corners_per_image_histogram'].get(str(c), 0)} "
                  f"({s['corners_per_image_histogram'].get(str(c), 0) / max(s['images'], 1):.1%})"
                  for s in summaries], f"{vicos.get(c, 0.0):.0%}"] for c in cats]
    low, high = MEAN_VISIBLE_CORNERS_TARGET
    vicos_mean = sum(k * share for k, share in vicos.items())
    rows.append(["mean", *[f"{s['corners_per_image_mean']:.2f}" + (f" {_flag(s['corners_per_image_check'])}"
                                                                   if s["corners_per_image_check"] else "")
                           for s in summaries], f"{vicos_mean:.1f} (target {low}-{high})"])
    return ["## Visible corners per image", "",
            "ViCoS (10 classes) column: the distribution its ten equally frequent configurations imply "
            "(4 corners: 3 classes, 3: 1, 2: 5, 1: 1). The mean of a synthetic set (one with meta files) is "
            f"checked against {low}-{high}.", "",
            *_table(["corners", *names, "ViCoS (10 classes)"], rows), "", f"![corners per image]({plot})", ""]


def _width_section(summaries: Sequence[dict[str, Any]], plot: str | None) -> list[str]:
    """Towel width in the frame: percentiles per dataset and the real datasets' figures."""
    lines = ["## Towel width in the frame", ""]
    with_width = [s for s in summaries if s.get("towel_width_fraction_percentiles")]
    if not with_width:
        return lines + ["No masks in these datasets: towel width not available.", ""]
    low, high = ARTF_TOWEL_WIDTH_FRACTION_P5_P95
    reference = {"5": f"aRTF {low:.0%}", "50": f"ViCoS ~{VICOS_TOWEL_WIDTH_FRACTION:.0%}", "95": f"aRTF {high:.0%}"}
    rows = [[f"{p}th percentile", *[f"{s['towel_width_fraction_percentiles'][str(p)]:.1%}" for s in with_width],
             reference.get(str(p), "-")] for p in WIDTH_PERCENTILES]
    lines += ["Width of the towel mask's bounding box as a fraction of the image width: how far the camera is. "
              "Real data: ViCoS about a fifth of the frame, aRTF 17-55 % (5th-95th percentile).", "",
              *_table(["", *[s["name"] for s in with_width], "real data"], rows), ""]
    return lines + ([f"![towel width]({plot})", ""] if plot else [])


def _domain_gap_section(gap: dict[str, Any] | None) -> list[str]:
    """KID between the dataset's images and the compared images (or why it was skipped)."""
    if gap is None:
        return []
    lines = ["## Domain gap (KID)", ""]
    if gap.get("skipped"):
        return lines + [f"KID skipped: {gap['skipped']}", ""]
    kid = gap["kid"]
    lines += [f"Kernel inception distance between the RGB images of **{gap['first']}** and **{gap['second']}** "
              f"(`{gap['second_root']}`, {gap['second_kind']}): unbiased MMD^2 with the kernel (x.y/d + 1)^3 on "
              f"ImageNet MobileNetV2 features (d = {domain_gap.FEATURE_DIM}), images {kid['image_size']} px "
              "centre crops. 0 means the two sets are indistinguishable at this sample size; lower is closer. "
              "Compare numbers only against the same photos with the same settings.", "",
              *_table(["", "value"], [
                  ["KID, mean over subsets", kid["mean"]],
                  ["std over subsets", kid["std"]],
                  ["90 % interval (5th-95th percentile)", f"{_fmt(kid['low'])} .. {_fmt(kid['high'])}"],
                  ["KID on all images", kid["full"]],
                  ["interval covers 0", "yes" if kid["low"] <= 0.0 <= kid["high"] else "no"],
                  ["images used", f"{kid['images'][0]} vs {kid['images'][1]}"],
                  ["subsets x subset size", f"{kid['subsets']} x {kid['subset_size']}"],
                  ["time [s] (features)", f"{kid['seconds']:.1f} ({kid['features_seconds']:.1f})"]]), ""]
    return lines


def render_markdown(summaries: Sequence[dict[str, Any]], plots: dict[str, str | None],
                    sheets: dict[str, str], tag_plots: dict[str, str],
                    domain: dict[str, Any] | None = None) -> str:
    """card.md from the statistics digests and the file names of the plots."""
    names = [s["name"] for s in summaries]
    title = " vs ".join(names)
    lines = [f"# Dataset card: {title}", "",
             "Generated by `python -m simgen.card`; statistics in `card.json`. Angles follow the ViCoS "
             "convention (dataset_contract/angles.py); plots show fractions so datasets of different sizes "
             "compare directly.", ""]
    rows = []
    for label, key in (("folder", "root"), ("images", "images"), ("images read (masks, meta, sizes)", "images_read"),
                       ("image sizes", "image_sizes"), ("visible corners", "visible_corners"),
                       ("visible corners per image (mean)", "corners_per_image_mean"),
                       ("towel area, median [px]", "towel_area_px_median"),
                       ("towel area, median [fraction of image]", "towel_area_fraction_median"),
                       ("images with meta (synthetic)", "images_with_meta"),
                       ("simulated towels (views of one share it)", "simulated_configurations")):
        values = []
        for s in summaries:
            v = s[key]
            if isinstance(v, dict):
                v = ", ".join(f"{k}: {c}" for k, c in list(v.items())[:3]) or "-"
            values.append(v)
        rows.append([label, *values])
    lines += ["## Overview", "", *_table(["", *names], rows), ""]
    lines += _domain_gap_section(domain)
    lines += _configuration_section(summaries, plots.get("configuration_classes"))
    lines += _corners_section(summaries, plots["corners_per_image"])
    lines += _width_section(summaries, plots.get("towel_width"))
    lines += ["## Approach angle", "", f"![approach angle histogram]({plots['angles']})", ""]
    lines += ["## Towel area", ""]
    lines += [f"![towel area]({plots['towel_area']})", ""] if plots.get("towel_area") else \
        ["No masks in these datasets: towel area not available.", ""]
    supports = sorted({k for s in summaries for k in s.get("corner_support_counts", {})})
    lines += ["## Corner visibility and occlusion reasons", ""]
    statuses = sorted({k for s in summaries for k in s["corner_status_rates"]})
    if statuses:
        occ_rows = [[k, *[(f"{s['corner_status_counts'][k]} ({s['corner_status_rates'][k]:.1%})"
                          if k in s["corner_status_counts"] else ("-" if not s["corner_status_rates"] else "0"))
                          for s in summaries]] for k in statuses]
        lines += ["Share of all four towel corners per image, from the per-sample meta files (synthetic data "
                  "only; a real dataset labels visible corners only).", "",
                  *_table(["status", *names], occ_rows), "", f"![corner status]({plots['corner_status']})", ""]
        if supports:
            support_rows = [[k, *[_count_share(s["corner_support_counts"].get(k, 0),
                                               sum(s["corner_support_counts"].values()))
                                  for s in summaries]] for k in supports]
            lines += ["What each corner lies on (`support` in the meta files):", "",
                      *_table(["support", *names], support_rows), ""]
    else:
        lines += ["No per-sample meta files: occlusion reasons are not available.", ""]
    lines += ["## Tags", "", "Texture families, cloths, backgrounds and the other tags, from paths and "
              "`manifest.json` `sample_tags`.", ""]
    tags = sorted({k for s in summaries for k in s["tags"]}, key=lambda t: ("texture" not in t, t))
    for tag in tags:
        values = sorted({v for s in summaries for v in s["tags"].get(tag, {})})
        shown = values[:_MAX_TAG_VALUES]
        tag_rows = [[v, *[s["tags"].get(tag, {}).get(v, 0) for s in summaries]] for v in shown]
        more = [f"... and {len(values) - len(shown)} more values (see card.json)", ""] if len(values) > len(shown) \
            else []
        lines += [f"### {tag}", "", *_table([tag, *names], tag_rows), "", *more, f"![{tag}]({tag_plots[tag]})", ""]
    lines += ["## Contact sheets", "", "Visible corners: green dots with the approach arrow (from outside towards "
              "the corner); hidden corners (synthetic meta): red crosses with the reason.", ""]
    for name, sheet in sheets.items():
        lines += [f"### {name}", "", f"![contact sheet {name}]({sheet})", ""]
    return "\n".join(lines)


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in name)


@dataclass(frozen=True)
class KidOptions:
    """Settings of the domain-gap meter (``kid.*`` in conf/card.yaml); see simgen.domain_gap."""

    enabled: bool = True
    max_images: int | None = 500
    image_size: int = 224
    batch_size: int = 32
    subsets: int = 100
    seed: int = 0


def is_photo_folder(folder: str | Path) -> bool:
    """A folder with no annotations.json at its root or one level down: unlabelled photos."""
    folder = Path(folder)
    return folder.is_dir() and not annotation_files(folder)


def measure_domain_gap(first: tuple[str, Dataset], second: tuple[str, Path, str],
                       options: KidOptions) -> dict[str, Any]:
    """KID between the first dataset's RGB images and ``second`` = (name, folder, kind);
    ``{"skipped": reason}`` where the meter cannot run, so the card is written anyway."""
    name, dataset = first
    second_name, second_root, kind = second
    record: dict[str, Any] = {"first": name, "second": second_name, "second_root": str(second_root),
                              "second_kind": kind}
    if not options.enabled:
        return {**record, "skipped": "disabled (kid.enabled=false)"}
    photos = domain_gap.image_paths(second_root)
    try:
        kid = domain_gap.kernel_inception_distance(
            [s.rgb_path for s in dataset], photos, max_images=options.max_images, image_size=options.image_size,
            batch_size=options.batch_size, subsets=options.subsets, seed=options.seed)
    except domain_gap.DomainGapUnavailable as exc:
        return {**record, "skipped": str(exc)}
    except ValueError as exc:  # too few images on one side, or an unreadable one (DatasetError)
        return {**record, "skipped": str(exc)}
    log.info("KID %s vs %s: %.4f (90%% %.4f .. %.4f), %d vs %d images, %.1f s", name, second_name, kid.mean,
             kid.low, kid.high, *kid.images, kid.seconds)
    return {**record, "kid": kid.as_dict()}


def write_card(datasets: Sequence[tuple[str, str | Path]], out: str | Path, max_images: int | None = None,
               sheet_count: int = 16, sheet_columns: int = 4, sheet_tile: int = 256,
               photos: tuple[str, str | Path] | None = None, kid: KidOptions | None = None) -> dict[str, Any]:
    """Write the card for one or two ``(name, folder)`` datasets into ``out``; return card.json's content.

    The domain gap (KID) is measured between the first dataset and ``photos`` (a plain
    ``(name, folder)`` of unlabelled images) or else the second dataset, when there is one.
    """
    out = Path(out)
    opened = [(name, open_dataset(folder)) for name, folder in datasets]
    if photos is not None and not domain_gap.image_paths(photos[1]):
        raise DatasetError(photos[1], "neither a dataset (no annotations.json) nor a folder of .jpg/.png photos")
    out.mkdir(parents=True, exist_ok=True)  # only once the inputs opened: a bad one leaves no card folder
    stats = [collect_stats(ds, name, max_images=max_images) for name, ds in opened]
    summaries = [s.summary() for s in stats]
    plots = {
        "corners_per_image": plot_corners_per_image(stats, out / "corners_per_image.png"),
        "angles": plot_angles(stats, out / "approach_angle.png"),
        "towel_area": plot_towel_area(stats, out / "towel_area.png"),
        "corner_status": plot_corner_status(stats, out / "corner_status.png"),
        "configuration_classes": plot_configuration_classes(summaries, out / "configuration_classes.png"),
        "towel_width": plot_towel_width(stats, out / "towel_width.png"),
    }
    tag_names = sorted({k for s in stats for k in s.tags})
    tag_plots = {tag: plot_tag(stats, tag, out / f"tag_{_safe(tag)}.png") for tag in tag_names}
    sheets = {}
    for name, ds in opened:
        if len(ds):
            picked = [ds[i] for i in pick_evenly(sheet_count, len(ds))]
            path = write_contact_sheet(picked, out / f"contact_sheet_{_safe(name)}.png", columns=sheet_columns,
                                       tile=sheet_tile, title=f"{name}: {len(picked)} of {len(ds)} images")
            sheets[name] = path.name
    for summary, (_, ds) in zip(summaries, opened):
        summary["manifest_counts"] = (ds.manifest or {}).get("counts")
    second = ((photos[0], Path(photos[1]), "photos") if photos is not None else
              (opened[1][0], opened[1][1].root, "dataset") if len(opened) > 1 else None)
    domain = measure_domain_gap(opened[0], second, kid or KidOptions()) if second else None
    card = {"datasets": summaries, "plots": plots, "tag_plots": tag_plots, "contact_sheets": sheets,
            "domain_gap": domain}
    atomic_write_json(out / "card.json", card)
    atomic_write_bytes(out / "card.md",
                       render_markdown(summaries, plots, sheets, tag_plots, domain).encode("utf-8"))
    log.info("dataset card written to %s", out / "card.md")
    return card


USAGE = "python -m simgen.card DATASET [compare=OTHER] [out=DIR]"


def check_inputs(cfg: Any) -> None:
    """One line naming a missing or wrong input (InputError), before anything is read or written."""
    from hydra.utils import to_absolute_path

    from dataset_contract.cli import check_folder, check_given, check_output_folder

    check_given(cfg, ("dataset",), USAGE)
    check_folder("dataset", to_absolute_path(str(cfg.dataset)))
    if cfg.compare:
        check_folder("compare", to_absolute_path(str(cfg.compare)), what="dataset or photo folder")
    if cfg.out:
        check_output_folder("out", to_absolute_path(str(cfg.out)))


def run(cfg: Any) -> dict[str, Any]:
    """Entry of ``python -m simgen.card``."""
    from hydra.utils import to_absolute_path

    check_inputs(cfg)
    first = Path(to_absolute_path(str(cfg.dataset)))
    datasets = [(str(cfg.name or first.name), first)]
    photos = None
    if cfg.compare:
        second = Path(to_absolute_path(str(cfg.compare)))
        second_name = str(cfg.compare_name or second.name)
        if second_name == datasets[0][0]:
            second_name += " (compare)"
        if is_photo_folder(second):
            photos = (second_name, second)
        else:
            datasets.append((second_name, second))
    out = Path(to_absolute_path(str(cfg.out))) if cfg.out else first / "card"
    kid = KidOptions(enabled=bool(cfg.kid.enabled), max_images=cfg.kid.max_images,
                     image_size=int(cfg.kid.image_size), batch_size=int(cfg.kid.batch_size),
                     subsets=int(cfg.kid.subsets), seed=int(cfg.kid.seed))
    card = write_card(datasets, out, max_images=cfg.max_images, sheet_count=int(cfg.contact_sheet.count),
                      sheet_columns=int(cfg.contact_sheet.columns), sheet_tile=int(cfg.contact_sheet.tile),
                      photos=photos, kid=kid)
    print(out / "card.md")
    digest: dict[str, Any] = {s["name"]: {"images": s["images"],
                                          "corners_per_image_mean": round(s["corners_per_image_mean"], 3)}
                              for s in card["datasets"]}
    gap = card["domain_gap"]
    if gap and gap.get("kid"):
        digest["kid"] = {k: round(gap["kid"][k], 4) for k in ("mean", "low", "high")} | {
            "seconds": round(gap["kid"]["seconds"], 1)}
    elif gap:
        digest["kid"] = f"skipped: {gap['skipped']}"
    print(json.dumps(digest))
    return card


def main() -> None:
    """``python -m simgen.card``: bad inputs are one line naming them, exit status 2."""
    import hydra

    from dataset_contract.cli import reports, run_app
    from dataset_contract.resources import config_path
    from simgen.cli_args import positional_to_override

    positional_to_override("dataset")
    task = reports("simgen.card", DatasetError)(run)
    run_app("simgen.card", hydra.main(version_base="1.3", config_path=config_path(), config_name="card")(task))


if __name__ == "__main__":
    main()
