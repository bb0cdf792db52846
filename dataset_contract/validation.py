"""List every problem of a dataset in the canonical layout, each naming its file.

:func:`dataset_contract.reader.open_dataset` stops at the first bad file; a user fixing
an 8,000-image download wants the whole list at once, so this module keeps going.

Checks (severity ``error`` unless noted):

* each annotations.json parses and is an object; each entry is well formed
  (:func:`dataset_contract.reader.parse_points`); a key found in two annotation files
  with different points;
* the image of every entry exists and its header is readable; a JPEG without its
  end-of-image marker or a PNG without IEND is reported as truncated (pixels are only
  decoded with ``decode_images=True``);
* every corner (x1, y1) lies in the image, 0 <= x1 <= width and 0 <= y1 <= height (the
  approach point (x2, y2) may lie outside: it is off the towel by construction);
  ``warning`` when (x2, y2) equals (x1, y1), which leaves the angle undefined;
* depth: when the dataset holds any ``depth/*.npy``, every image must have one (an
  RGB-only dataset is valid, so there it is not asked for); a depth file must be a 2-D
  numeric array of the image's size (read from the .npy header, not loaded). Invalid
  readings (0, inf, NaN, negative, > 1e4 mm) are normal sensor output, not problems;
* a mask, when present, must be readable and of the image's size;
* every image under an ``rgb/`` folder has an annotation entry (an image without one
  is usually the remainder of an interrupted job). Images covered by an annotation file
  that cannot be read are not listed again: that file is the one problem.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dataset_contract.errors import DatasetError
from dataset_contract.reader import ANNOTATIONS_FILE, annotation_files, parse_points, read_json

IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png")


@dataclass(frozen=True)
class Problem:
    """One finding: the file it is about, what is wrong, and ``error`` or ``warning``."""

    path: str
    message: str
    severity: str = "error"

    def __str__(self) -> str:
        return f"{self.severity}: {self.path}: {self.message}"


def _image_header(path: Path, decode: bool) -> tuple[tuple[int, int] | None, str | None]:
    """((width, height) or None, problem or None) from the header (plus a truncation check)."""
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as im:
            size = im.size
            fmt = im.format
            if decode:
                im.load()
    except FileNotFoundError:
        return None, "image file not found"
    except (UnidentifiedImageError, OSError, SyntaxError, ValueError) as exc:
        return None, f"unreadable image ({exc})"
    if not decode:
        with open(path, "rb") as fh:
            fh.seek(0, 2)
            fh.seek(max(0, fh.tell() - 64))
            tail = fh.read()
        if fmt == "JPEG" and b"\xff\xd9" not in tail:
            return size, "truncated image (JPEG end-of-image marker missing)"
        if fmt == "PNG" and b"IEND" not in tail:
            return size, "truncated image (PNG IEND chunk missing)"
    return size, None


def _depth_shape(path: Path) -> tuple[tuple[int, ...] | None, str | None]:
    """(shape or None, problem or None) from the .npy header only (memory-mapped)."""
    try:
        arr = np.load(path, mmap_mode="r", allow_pickle=False)
    except FileNotFoundError:
        return None, "depth file not found"
    except (ValueError, OSError, EOFError) as exc:
        return None, f"unreadable depth file ({exc})"
    if not isinstance(arr, np.ndarray) or not np.issubdtype(arr.dtype, np.number):
        return None, f"depth must be a numeric array, got {getattr(arr, 'dtype', type(arr))}"
    shape = arr.shape[:2] if arr.ndim == 3 and arr.shape[-1] == 1 else arr.shape
    if len(shape) != 2:
        return None, f"depth must be 2-D (H, W), got shape {arr.shape}"
    return tuple(shape), None


def _entries(root: Path, problems: list[Problem], mentioned: set[str],
             broken: list[str]) -> dict[str, tuple[Path, np.ndarray]]:
    """key -> (annotation file, (N, 4) points) of every well-formed entry; problems appended.

    ``mentioned`` collects every key with an entry (well formed or not) and ``broken``
    the folders (relative, "." for the root) whose annotations.json cannot be read, so
    their images are not also reported as unannotated: one cause, one problem.
    """
    files = annotation_files(root)
    if not files:
        problems.append(Problem(str(root / ANNOTATIONS_FILE), "no annotations.json at the root or one level down"))
    entries: dict[str, tuple[Path, np.ndarray]] = {}
    for json_path in files:
        try:
            data = read_json(json_path)
        except DatasetError as exc:
            problems.append(Problem(exc.path, exc.problem))
            broken.append(json_path.parent.relative_to(root).as_posix())
            continue
        prefix = json_path.parent.relative_to(root).as_posix()
        if not isinstance(data, dict):
            problems.append(Problem(str(json_path), "top level must be an object keyed by image path"))
            broken.append(prefix)
            continue
        for raw_key, value in data.items():
            key = raw_key if prefix == "." else f"{prefix}/{raw_key}"
            mentioned.add(key)
            try:
                points, _ = parse_points(value, json_path, raw_key)
            except DatasetError as exc:
                problems.append(Problem(exc.path, exc.problem))
                continue
            if key in entries and not np.array_equal(entries[key][1], points):
                problems.append(Problem(str(json_path), f"entry {raw_key!r} disagrees with {entries[key][0]}"))
                continue
            entries.setdefault(key, (json_path, points))
    return entries


def _images_on_disk(root: Path) -> Iterable[Path]:
    for path in root.rglob("*"):
        if path.parent.name == "rgb" and path.suffix.lower() in IMAGE_SUFFIXES and path.is_file():
            yield path


def validate_dataset(root: str | Path, decode_images: bool = False) -> list[Problem]:
    """Every problem of the dataset at ``root``, sorted by file; empty when it is valid.

    Cost: one header read per image and per depth file, so 8,000 full-HD RGB-D samples
    take seconds; ``decode_images=True`` also decodes every image (catches corruption
    inside the compressed data, at ~20 ms per full-HD JPEG).
    """
    root = Path(root)
    if not root.is_dir():
        return [Problem(str(root), "dataset folder not found")]
    problems: list[Problem] = []
    mentioned: set[str] = set()
    broken: list[str] = []
    entries = _entries(root, problems, mentioned, broken)
    has_depth = any(root.rglob("depth/*.npy"))
    for key, (json_path, points) in sorted(entries.items()):
        rgb = root / key
        size, issue = _image_header(rgb, decode_images)
        if issue:
            problems.append(Problem(str(rgb), f"{issue} (entry {key!r} in {json_path})"))
        depth = rgb.parent.parent / "depth" / (rgb.stem + ".npy")
        if has_depth or depth.exists():
            shape, depth_issue = _depth_shape(depth)
            if depth_issue:
                problems.append(Problem(str(depth), depth_issue))
            elif size is not None and shape != (size[1], size[0]):
                problems.append(Problem(str(depth), f"depth is {shape[1]}x{shape[0]} but the image is "
                                                    f"{size[0]}x{size[1]}"))
        mask = rgb.parent.parent / "mask" / (rgb.stem + ".png")
        if mask.exists():
            mask_size, mask_issue = _image_header(mask, decode_images)
            if mask_issue:
                problems.append(Problem(str(mask), mask_issue))
            elif size is not None and mask_size != size:
                problems.append(Problem(str(mask), f"mask is {mask_size[0]}x{mask_size[1]} but the image is "
                                                   f"{size[0]}x{size[1]}"))
        if size is not None:
            width, height = size
            for i, (x1, y1, x2, y2) in enumerate(points.tolist()):
                if not (0 <= x1 <= width and 0 <= y1 <= height):
                    problems.append(Problem(str(json_path), f"entry {key!r}: point {i} corner ({x1:g}, {y1:g}) "
                                                            f"is outside the {width}x{height} image"))
                elif x1 == x2 and y1 == y2:
                    problems.append(Problem(str(json_path), f"entry {key!r}: point {i} approach point equals the "
                                                            "corner, so its angle is undefined", "warning"))
    for image in sorted(_images_on_disk(root)):
        key = image.relative_to(root).as_posix()
        under_broken = any(b == "." or key.startswith(b + "/") for b in broken)
        if key not in mentioned and not under_broken:
            problems.append(Problem(str(image), "image has no annotation entry"))
    return sorted(problems, key=lambda p: (p.path, p.message))


def errors(problems: Iterable[Problem]) -> list[Problem]:
    return [p for p in problems if p.severity == "error"]
