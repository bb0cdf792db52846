"""Contact sheet: a grid of dataset images with their labels drawn, for checking by eye.

Visible corners (the annotation's points) are green dots with a yellow arrow along the
approach direction, from outside towards the corner (ViCoS convention, see
dataset_contract.angles). Hidden corners, known only for synthetic data (meta file),
are red crosses with the reason (``self``, ``clutter``, ``frame``); a corner out of
frame is drawn clamped to the border. Looking at this sheet is how we check that every
label sits on a towel corner and every hidden corner really is hidden.

``python -m simgen.contact_sheet DATASET [count=16 columns=4 tile=256 out=PNG] [group_by=TAG]``

With ``group_by=configuration`` (or any tag) it writes one sheet per tag value, e.g.
``contact_sheet_configuration=fold_1x.png``, so every configuration class (or texture
family, crumple mode ...) can be looked at on its own rather than as the few samples
an evenly spread sheet happens to pick.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from dataset_contract.angles import approach_angle
from dataset_contract.reader import Dataset, Sample

#: Short labels for the hidden reasons of docs/formats.md.
REASON_LABELS = {"self_occluded": "self", "occluded_by_clutter": "clutter", "out_of_frame": "frame",
                 "stacked": "stacked"}
_VISIBLE = (40, 255, 60)
_ARROW = (255, 230, 0)
_HIDDEN = (255, 40, 40)
_ARROW_PX = 20.0  # drawn arrow length in tile pixels, whatever the label's (x2, y2) distance


def hidden_corners(meta: dict[str, Any] | None) -> list[tuple[float, float, str]]:
    """(x, y, reason) in image pixels for every hidden corner listed in a meta record."""
    out = []
    for corner in (meta or {}).get("corners", []) or []:
        if corner.get("visible", True):
            continue
        pixel = corner.get("pixel", corner.get("uv", corner.get("xy")))
        if pixel is None or len(pixel) < 2 or not all(np.isfinite(pixel[:2])):
            continue
        out.append((float(pixel[0]), float(pixel[1]), str(corner.get("hidden_reason") or "hidden")))
    return out


def _font(size: int) -> ImageFont.ImageFont:
    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1 has only the fixed bitmap font
        return ImageFont.load_default()


def _outlined_text(draw: ImageDraw.ImageDraw, xy: tuple[float, float], text: str, fill, font) -> None:
    x, y = xy
    for dx, dy in ((-1, 0), (1, 0), (0, -1), (0, 1)):
        draw.text((x + dx, y + dy), text, fill=(0, 0, 0), font=font)
    draw.text((x, y), text, fill=fill, font=font)


def draw_labels(rgb: np.ndarray, points: np.ndarray, hidden: Sequence[tuple[float, float, str]] = (),
                tile: int = 256, caption: str = "") -> Image.Image:
    """One tile: ``rgb`` (H, W, 3) uint8 scaled so its longer side is ``tile`` px, with
    ``points`` (N, 4) (x1, y1, x2, y2) and ``hidden`` (x, y, reason) in image pixels."""
    height, width = rgb.shape[:2]
    scale = tile / max(height, width)
    size = (max(1, round(width * scale)), max(1, round(height * scale)))
    image = Image.fromarray(np.ascontiguousarray(rgb[..., :3])).convert("RGB").resize(size, Image.BILINEAR)
    draw = ImageDraw.Draw(image)
    font = _font(max(9, tile // 22))
    radius = max(2.5, tile / 90)
    points = np.asarray(points, dtype=np.float64).reshape(-1, 4)
    thetas = approach_angle(points) if len(points) else np.zeros(0)
    for (x1, y1, _, _), theta in zip(points, thetas):
        # Pixel centres sit at integer coordinates: the centre of pixel (0, 0) is (0, 0).
        cx, cy = (x1 + 0.5) * scale - 0.5, (y1 + 0.5) * scale - 0.5
        ux, uy = np.sin(theta), np.cos(theta)  # unit vector outer point -> corner
        tail = (cx - _ARROW_PX * ux, cy - _ARROW_PX * uy)
        tip = (cx - 1.5 * radius * ux, cy - 1.5 * radius * uy)
        draw.line([tail, tip], fill=_ARROW, width=2)
        for side in (+1, -1):  # arrowhead: two short strokes back from the tip, +-30 degrees
            a = theta + side * np.pi / 6
            draw.line([tip, (tip[0] - 6 * np.sin(a), tip[1] - 6 * np.cos(a))], fill=_ARROW, width=2)
        draw.ellipse([cx - radius, cy - radius, cx + radius, cy + radius], fill=_VISIBLE, outline=(0, 0, 0))
    for x, y, reason in hidden:
        cx = min(max((x + 0.5) * scale - 0.5, 4), size[0] - 5)
        cy = min(max((y + 0.5) * scale - 0.5, 4), size[1] - 5)
        r = radius + 1
        for a, b in (((cx - r, cy - r), (cx + r, cy + r)), ((cx - r, cy + r), (cx + r, cy - r))):
            draw.line([a, b], fill=(0, 0, 0), width=4)
            draw.line([a, b], fill=_HIDDEN, width=2)
        label = REASON_LABELS.get(reason, reason)
        tx = cx + r + 2 if cx < size[0] * 0.75 else cx - r - 2 - draw.textlength(label, font=font)
        _outlined_text(draw, (tx, cy - r - 2), label, _HIDDEN, font)
    if caption:
        _outlined_text(draw, (3, 2), caption, (255, 255, 255), font)
    return image


def pick_evenly(count: int, total: int) -> list[int]:
    """Up to ``count`` indices spread evenly over ``range(total)`` (deterministic)."""
    if total <= 0 or count <= 0:
        return []
    return sorted({int(round(i)) for i in np.linspace(0, total - 1, min(count, total))})


def write_contact_sheet(samples: Sequence[Sample], out_path: str | Path, columns: int = 4, tile: int = 256,
                        title: str = "") -> Path:
    """Draw every sample in ``samples`` into a grid PNG at ``out_path``; returns the path."""
    if not samples:
        raise ValueError("contact sheet needs at least one sample")
    tiles = []
    for sample in samples:
        meta = sample.load_meta()
        hidden = hidden_corners(meta)
        name = Path(sample.key).stem
        caption = f"{name[-24:]}  {len(sample.points)} vis" + (f" / {len(hidden)} hid" if meta else "")
        tiles.append(draw_labels(sample.load_rgb(), sample.points, hidden, tile=tile, caption=caption))
    columns = max(1, min(columns, len(tiles)))
    rows = -(-len(tiles) // columns)
    cell_w = max(t.width for t in tiles)
    cell_h = max(t.height for t in tiles)
    header = 22 if title else 0
    sheet = Image.new("RGB", (columns * (cell_w + 4) + 4, header + rows * (cell_h + 4) + 4), (30, 30, 30))
    if title:
        ImageDraw.Draw(sheet).text((6, 4), title, fill=(255, 255, 255), font=_font(14))
    for i, image in enumerate(tiles):
        r, c = divmod(i, columns)
        sheet.paste(image, (4 + c * (cell_w + 4), header + 4 + r * (cell_h + 4)))
    out_path = Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    sheet.save(out_path)
    return out_path


#: Group name of the samples that lack the ``group_by`` tag (they get a sheet too).
UNTAGGED = "untagged"


def group_by_tag(samples: Sequence[Sample], tag: str) -> dict[str, list[Sample]]:
    """Samples by the value of ``tag`` (sorted by value; untagged ones under UNTAGGED)."""
    groups: dict[str, list[Sample]] = {}
    for sample in samples:
        groups.setdefault(str(sample.tags.get(tag, UNTAGGED)), []).append(sample)
    return dict(sorted(groups.items()))


def grouped_sheet_path(out: str | Path, tag: str, value: str) -> Path:
    """``out`` with ``_<tag>=<value>`` before the suffix; unsafe characters become ``_``."""
    out = Path(out)
    safe = "".join(c if c.isalnum() or c in "-_.=" else "_" for c in f"{tag}={value}")
    return out.with_name(f"{out.stem}_{safe}{out.suffix}")


def write_grouped_contact_sheets(dataset: Dataset, tag: str, out: str | Path, count: int = 16, columns: int = 4,
                                 tile: int = 256) -> dict[str, Path]:
    """One contact sheet per value of ``tag``, each of up to ``count`` evenly spread samples
    of that value; returns {value: path}. Raises ValueError when no sample has the tag."""
    groups = group_by_tag(dataset.samples, tag)
    if set(groups) == {UNTAGGED}:
        known = sorted({k for s in dataset.samples for k in s.tags})
        raise ValueError(f"group_by={tag!r}: no sample has that tag; tags in this dataset: {', '.join(known)}")
    paths = {}
    for value, members in groups.items():
        picked = [members[i] for i in pick_evenly(count, len(members))]
        paths[value] = write_contact_sheet(
            picked, grouped_sheet_path(out, tag, value), columns=columns, tile=tile,
            title=f"{dataset.root.name}: {tag}={value}: {len(picked)} of {len(members)} images")
    return paths


USAGE = "python -m simgen.contact_sheet DATASET [out=FILE.png] [count=16] [group_by=TAG]"


def run(cfg: Any) -> Path | list[Path]:
    """Entry of ``python -m simgen.contact_sheet``: one sheet, or one per tag value with ``group_by``."""
    from hydra.utils import to_absolute_path

    from dataset_contract.cli import check_folder, check_given
    from dataset_contract.reader import open_dataset

    check_given(cfg, ("dataset",), USAGE)
    check_folder("dataset", to_absolute_path(str(cfg.dataset)))
    if cfg.out and Path(to_absolute_path(str(cfg.out))).is_dir():
        from dataset_contract.cli import InputError

        raise InputError(f"out={cfg.out} is a folder; give the sheet's file name (.png or .jpg)")
    dataset = open_dataset(to_absolute_path(str(cfg.dataset)))
    out = Path(to_absolute_path(str(cfg.out))) if cfg.out else dataset.root / "contact_sheet.png"
    if cfg.get("group_by"):
        paths = list(write_grouped_contact_sheets(dataset, str(cfg.group_by), out, count=int(cfg.count),
                                                  columns=int(cfg.columns), tile=int(cfg.tile)).values())
        for path in paths:
            print(path)
        return paths
    picked = [dataset[i] for i in pick_evenly(int(cfg.count), len(dataset))]
    path = write_contact_sheet(picked, out, columns=int(cfg.columns), tile=int(cfg.tile),
                               title=f"{dataset.root.name}: {len(picked)} of {len(dataset)} images")
    print(path)
    return path


def main() -> None:
    """``python -m simgen.contact_sheet``: bad inputs are one line naming them, exit status 2."""
    import hydra

    from dataset_contract.cli import reports, run_app
    from dataset_contract.errors import DatasetError
    from dataset_contract.resources import config_path
    from simgen.cli_args import positional_to_override

    positional_to_override("dataset")
    # ValueError: an empty dataset, an unknown group_by tag, an out= suffix
    task = reports("simgen.contact_sheet", DatasetError, ValueError)(run)
    run_app("simgen.contact_sheet",
            hydra.main(version_base="1.3", config_path=config_path(), config_name="contact_sheet")(task))


if __name__ == "__main__":
    main()
