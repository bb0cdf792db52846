"""A disk cache of decoded, resized network inputs, shared by all DataLoader workers.

Decoding a 1920x1080 JPEG and its 8 MB depth map, then resizing them, costs far more
CPU than a training step of a small model consumes. The cache stores every sample once,
already at the training size, in two memory-mapped .npy files (uint8 RGB, float16 depth);
workers read them through the page cache, so N workers do not hold N copies.

The cache is keyed by the dataset's sample keys, the size and the depth scale, and is
written atomically (temporary files, then a rename), so an interrupted build is simply
rebuilt and a stale cache is never read.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
from tqdm import tqdm

from dataset_contract.io import atomic_write_json

CACHE_VERSION = 1


def cache_fingerprint(root: Path, keys: Sequence[str], size: tuple[int, int], with_depth: bool,
                      max_depth_m: float, depth_encoding: str = "absolute") -> str:
    description = {"version": CACHE_VERSION, "root": str(Path(root).resolve()), "keys": list(keys),
                   "size": list(size), "depth": with_depth, "max_depth_m": max_depth_m}
    if depth_encoding != "absolute":  # keeps the names of existing absolute-depth caches
        description["depth_encoding"] = depth_encoding
    text = json.dumps(description)
    return hashlib.sha1(text.encode()).hexdigest()[:16]


class ResizedImageCache:
    """Memory-mapped (N, H, W, 3) uint8 RGB and optional (N, H, W) float16 depth."""

    def __init__(self, folder: Path) -> None:
        self.folder = Path(folder)
        self._rgb: np.ndarray | None = None
        self._depth: np.ndarray | None = None

    @property
    def complete(self) -> bool:
        return (self.folder / "done.json").is_file()

    def build(self, count: int, size: tuple[int, int], with_depth: bool,
              load: Callable[[int], tuple[np.ndarray, np.ndarray | None]], description: str) -> None:
        """Fill the cache with ``load(i) -> (rgb (h, w, 3) uint8, depth (h, w) float | None)``."""
        self.folder.mkdir(parents=True, exist_ok=True)
        height, width = size
        tmp_rgb = self.folder / f".rgb.{os.getpid()}.npy"
        tmp_depth = self.folder / f".depth.{os.getpid()}.npy"
        rgb = np.lib.format.open_memmap(tmp_rgb, mode="w+", dtype=np.uint8, shape=(count, height, width, 3))
        depth = (np.lib.format.open_memmap(tmp_depth, mode="w+", dtype=np.float16, shape=(count, height, width))
                 if with_depth else None)
        for i in tqdm(range(count), desc=description, unit="img", leave=False, disable=count < 50):
            image, depth_i = load(i)
            rgb[i] = image
            if depth is not None:
                depth[i] = depth_i
        rgb.flush()
        del rgb
        os.replace(tmp_rgb, self.folder / "rgb.npy")
        if depth is not None:
            depth.flush()
            del depth
            os.replace(tmp_depth, self.folder / "depth.npy")
        atomic_write_json(self.folder / "done.json", {"count": count, "size": list(size), "depth": with_depth})

    def read(self, index: int) -> tuple[np.ndarray, np.ndarray | None]:
        """(rgb (h, w, 3) uint8, depth (h, w) float32 or None), opened lazily per process."""
        if self._rgb is None:
            self._rgb = np.load(self.folder / "rgb.npy", mmap_mode="r")
            depth_path = self.folder / "depth.npy"
            self._depth = np.load(depth_path, mmap_mode="r") if depth_path.is_file() else None
        depth = None if self._depth is None else np.asarray(self._depth[index], dtype=np.float32)
        return np.array(self._rgb[index]), depth

    def __getstate__(self) -> dict:
        # Memory maps are reopened in each worker rather than pickled.
        return {"folder": self.folder, "_rgb": None, "_depth": None}
