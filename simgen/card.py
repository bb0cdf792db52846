"""``python -m simgen.card DATASET [compare=OTHER] [out=DIR]``: a dataset card.

Writes card.md (tables and plots, readable on GitHub), card.json (the statistics of
:mod:`simgen.dataset_stats`), PNG plots and a contact sheet per dataset. It works on
any dataset in the canonical layout, the real ViCoS Towel Dataset included, so a
synthetic set can be put beside the real one: every plot overlays both datasets as
fractions (not counts), and every table has one column per dataset.
"""

from __future__ import annotations

import json
import logging
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from dataset_contract.io import atomic_write_bytes, atomic_write_json
from dataset_contract.reader import open_dataset
from simgen.contact_sheet import pick_evenly, write_contact_sheet
from simgen.dataset_stats import ANGLE_BINS_DEG, DatasetStats, collect_stats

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
    ax.set_xlabel("visible corners per image")
    ax.set_ylabel("fraction of images")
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


def render_markdown(summaries: Sequence[dict[str, Any]], plots: dict[str, str | None],
                    sheets: dict[str, str], tag_plots: dict[str, str]) -> str:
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
                       ("images with meta (synthetic)", "images_with_meta")):
        values = []
        for s in summaries:
            v = s[key]
            if isinstance(v, dict):
                v = ", ".join(f"{k}: {c}" for k, c in list(v.items())[:3]) or "-"
            values.append(v)
        rows.append([label, *values])
    lines += ["## Overview", "", *_table(["", *names], rows), ""]

    cats = sorted({k for s in summaries for k in s["corners_per_image_histogram"]}, key=int)
    hist_rows = [[c, *[f"{s['corners_per_image_histogram'].get(c, 0)} "
                       f"({s['corners_per_image_histogram'].get(c, 0) / max(s['images'], 1):.1%})"
                       for s in summaries]] for c in cats]
    lines += ["## Visible corners per image", "", *_table(["corners", *names], hist_rows), "",
              f"![corners per image]({plots['corners_per_image']})", ""]
    lines += ["## Approach angle", "", f"![approach angle histogram]({plots['angles']})", ""]
    lines += ["## Towel area", ""]
    lines += [f"![towel area]({plots['towel_area']})", ""] if plots.get("towel_area") else \
        ["No masks in these datasets: towel area not available.", ""]
    lines += ["## Corner visibility and occlusion reasons", ""]
    statuses = sorted({k for s in summaries for k in s["corner_status_rates"]})
    if statuses:
        occ_rows = [[k, *[(f"{s['corner_status_counts'][k]} ({s['corner_status_rates'][k]:.1%})"
                          if k in s["corner_status_counts"] else ("-" if not s["corner_status_rates"] else "0"))
                          for s in summaries]] for k in statuses]
        lines += ["Share of all four towel corners per image, from the per-sample meta files (synthetic data "
                  "only; a real dataset labels visible corners only).", "",
                  *_table(["status", *names], occ_rows), "", f"![corner status]({plots['corner_status']})", ""]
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


def write_card(datasets: Sequence[tuple[str, str | Path]], out: str | Path, max_images: int | None = None,
               sheet_count: int = 16, sheet_columns: int = 4, sheet_tile: int = 256) -> dict[str, Any]:
    """Write the card for one or two ``(name, folder)`` datasets into ``out``; return card.json's content."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    opened = [(name, open_dataset(folder)) for name, folder in datasets]
    stats = [collect_stats(ds, name, max_images=max_images) for name, ds in opened]
    plots = {
        "corners_per_image": plot_corners_per_image(stats, out / "corners_per_image.png"),
        "angles": plot_angles(stats, out / "approach_angle.png"),
        "towel_area": plot_towel_area(stats, out / "towel_area.png"),
        "corner_status": plot_corner_status(stats, out / "corner_status.png"),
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
    summaries = [s.summary() for s in stats]
    for summary, (_, ds) in zip(summaries, opened):
        summary["manifest_counts"] = (ds.manifest or {}).get("counts")
    card = {"datasets": summaries, "plots": plots, "tag_plots": tag_plots, "contact_sheets": sheets}
    atomic_write_json(out / "card.json", card)
    atomic_write_bytes(out / "card.md", render_markdown(summaries, plots, sheets, tag_plots).encode("utf-8"))
    log.info("dataset card written to %s", out / "card.md")
    return card


def run(cfg: Any) -> dict[str, Any]:
    """Entry of ``python -m simgen.card``."""
    from hydra.utils import to_absolute_path

    first = Path(to_absolute_path(str(cfg.dataset)))
    datasets = [(str(cfg.name or first.name), first)]
    if cfg.compare:
        second = Path(to_absolute_path(str(cfg.compare)))
        second_name = str(cfg.compare_name or second.name)
        if second_name == datasets[0][0]:
            second_name += " (compare)"
        datasets.append((second_name, second))
    out = Path(to_absolute_path(str(cfg.out))) if cfg.out else first / "card"
    card = write_card(datasets, out, max_images=cfg.max_images, sheet_count=int(cfg.contact_sheet.count),
                      sheet_columns=int(cfg.contact_sheet.columns), sheet_tile=int(cfg.contact_sheet.tile))
    print(out / "card.md")
    digest = {s["name"]: {"images": s["images"], "corners_per_image_mean": round(s["corners_per_image_mean"], 3)}
              for s in card["datasets"]}
    print(json.dumps(digest))
    return card


if __name__ == "__main__":
    import hydra

    from simgen.cli_args import positional_to_override

    positional_to_override("dataset")
    hydra.main(version_base="1.3", config_path="../conf", config_name="card")(run)()
