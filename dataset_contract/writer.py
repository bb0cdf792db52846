"""Write datasets in the canonical layout (used by simgen and the converters).

Every file is written atomically, so a dataset folder never holds a truncated sample;
annotations.json and manifest.json are rebuilt from the per-sample files, which makes
a killed or sharded job resumable by simply rerunning it.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from dataset_contract.io import atomic_save_image, atomic_save_npy, atomic_write_json
from dataset_contract.reader import ANNOTATIONS_FILE, MANIFEST_FILE, read_json


def sample_paths(root: str | Path, stem: str, folder: str = "", rgb_suffix: str = ".jpg") -> dict[str, Path]:
    base = Path(root) / folder if folder else Path(root)
    return {
        "rgb": base / "rgb" / f"{stem}{rgb_suffix}",
        "depth": base / "depth" / f"{stem}.npy",
        "mask": base / "mask" / f"{stem}.png",
        "instance": base / "instance" / f"{stem}.png",
        "meta": base / "meta" / f"{stem}.json",
    }


def write_sample(root: str | Path, stem: str, rgb: np.ndarray, points: np.ndarray,
                 depth_mm: np.ndarray | None = None, mask: np.ndarray | None = None,
                 instance: np.ndarray | None = None, meta: dict[str, Any] | None = None,
                 folder: str = "", rgb_suffix: str = ".jpg", jpeg_quality: int = 95) -> str:
    """Write one sample; the meta file is written last and marks the sample complete.

    ``meta`` gets the sample's ``points`` added so annotations.json can be rebuilt from
    the meta files alone. Returns the annotation key.
    """
    paths = sample_paths(root, stem, folder, rgb_suffix)
    kwargs = {"quality": jpeg_quality} if rgb_suffix in (".jpg", ".jpeg") else {}
    atomic_save_image(paths["rgb"], rgb, **kwargs)
    if depth_mm is not None:
        atomic_save_npy(paths["depth"], depth_mm.astype(np.float32))
    if mask is not None:
        atomic_save_image(paths["mask"], (np.asarray(mask) > 0).astype(np.uint8) * 255)
    if instance is not None:
        # 8-bit when the ids fit (the common case), 16-bit PNG otherwise so ids never wrap.
        ids = np.asarray(instance)
        wide = ids.size > 0 and int(ids.max()) > 255
        atomic_save_image(paths["instance"], ids.astype(np.uint16 if wide else np.uint8))
    key = paths["rgb"].relative_to(Path(root)).as_posix()
    record = dict(meta or {})
    record["key"] = key
    record["points"] = np.asarray(points, dtype=np.float64).reshape(-1, 4).tolist()
    atomic_write_json(paths["meta"], record)
    return key


def completed_meta_files(root: str | Path) -> list[Path]:
    return sorted(Path(root).glob("**/meta/*.json"))


def rebuild_index(root: str | Path, manifest: dict[str, Any],
                  summarize: Callable[[list[dict[str, Any]]], dict[str, Any]] | None = None) -> int:
    """Rebuild annotations.json and manifest.json from every finished sample's meta file.

    Sample tags found under ``meta['tags']`` go to ``manifest['sample_tags']``. When
    ``summarize`` is given it receives every meta record (read once, here) and the dict
    it returns is merged into the manifest, so dataset-wide statistics come from the same
    scan as the index. Returns the number of samples indexed.
    """
    root = Path(root)
    annotations: dict[str, Any] = {}
    sample_tags: dict[str, dict[str, str]] = {}
    metas: list[dict[str, Any]] = []
    for meta_path in completed_meta_files(root):
        meta = read_json(meta_path)
        metas.append(meta)
        annotations[meta["key"]] = {"points": meta["points"]}
        if meta.get("tags"):
            sample_tags[meta["key"]] = {k: str(v) for k, v in meta["tags"].items()}
    extra = summarize(metas) if summarize is not None else {}
    atomic_write_json(root / ANNOTATIONS_FILE, dict(sorted(annotations.items())), indent=None)
    atomic_write_json(root / MANIFEST_FILE, {**manifest, **extra, "num_samples": len(annotations),
                                             "sample_tags": sample_tags})
    return len(annotations)
