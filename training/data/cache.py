"""A disk cache of decoded, resized network inputs, shared by all DataLoader workers.

Decoding a 1920x1080 JPEG and its 8 MB depth map, then resizing them, costs far more
CPU than a training step of a small model consumes. The cache stores every sample once,
already at the training size, in two memory-mapped .npy files (uint8 RGB, float16 depth);
workers read them through the page cache, so N workers do not hold N copies.

The cache is keyed by the dataset's sample keys, the size, the resize mode and the depth
scale, and is written atomically (temporary files, then a rename), so an interrupted
build is simply rebuilt and a stale cache is never read.

Layouts: when every sample has one shape (the ``stretch`` resize) the files are (N, H, W,
3) and (N, H, W), as always; when shapes differ (``short_side``: 16:9, 4:3 and square
frames at one short side) the pixels of all samples are concatenated into (P, 3) and
(P,) arrays, P the total pixel count, with a (N, 2) ``shapes.npy`` giving each sample's
(height, width), so a 455x256 frame costs its own pixels and no padding.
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

CACHE_VERSION = 2  # 2: names hash the files' sizes and times (every cache rebuilt once)


def cache_fingerprint(root: Path, keys: Sequence[str], shape: tuple[int, int], with_depth: bool,
                      max_depth_m: float, depth_encoding: str, resize: str,
                      file_stamps: Sequence[Sequence[int]]) -> str:
    """The cache folder's name: a hash of what the cached inputs depend on. ``shape`` is
    the configured input's array shape (height, width) (the dataset's size, (width,
    height), turned round); it is hashed under the key "size". ``file_stamps`` (each
    sample's file sizes and modification times) make a regenerated dataset, same keys and
    all, get a cache of its own."""
    description = {"version": CACHE_VERSION, "root": str(Path(root).resolve()), "keys": list(keys),
                   "size": list(shape), "depth": with_depth, "max_depth_m": max_depth_m,
                   "depth_encoding": depth_encoding, "resize": resize,
                   "file_stamps": [list(stamp) for stamp in file_stamps]}
    text = json.dumps(description)
    return hashlib.sha1(text.encode()).hexdigest()[:16]


class ResizedImageCache:
    """Memory-mapped uint8 RGB and optional float16 depth of N samples (layouts above)."""

    def __init__(self, folder: Path) -> None:
        self.folder = Path(folder)
        self._rgb: np.ndarray | None = None
        self._depth: np.ndarray | None = None
        self._offsets: np.ndarray | None = None  # (N + 1,) pixel offsets, variable-shape layout only
        self._shapes: np.ndarray | None = None

    @property
    def complete(self) -> bool:
        return (self.folder / "done.json").is_file()

    def build(self, count: int, shapes: tuple[int, int] | Sequence[tuple[int, int]], with_depth: bool,
              load: Callable[[int], tuple[np.ndarray, np.ndarray | None]], description: str) -> None:
        """Fill the cache with ``load(i) -> (rgb (h, w, 3) uint8, depth (h, w) float | None)``.

        ``shapes`` is one (h, w) for all samples, or one per sample (known beforehand, from
        the image headers, so the files can be allocated once)."""
        self.folder.mkdir(parents=True, exist_ok=True)
        per_sample = _per_sample_shapes(count, shapes)
        uniform = len({tuple(shape) for shape in per_sample}) <= 1
        tmp_rgb = self.folder / f".rgb.{os.getpid()}.npy"
        tmp_depth = self.folder / f".depth.{os.getpid()}.npy"
        if uniform:
            height, width = per_sample[0] if count else (0, 0)
            rgb_shape: tuple[int, ...] = (count, height, width, 3)
            depth_shape: tuple[int, ...] = (count, height, width)
        else:
            pixels = int(sum(h * w for h, w in per_sample))
            rgb_shape, depth_shape = (pixels, 3), (pixels,)
        offsets = np.concatenate([[0], np.cumsum([h * w for h, w in per_sample])]).astype(np.int64)
        rgb = np.lib.format.open_memmap(tmp_rgb, mode="w+", dtype=np.uint8, shape=rgb_shape)
        depth = (np.lib.format.open_memmap(tmp_depth, mode="w+", dtype=np.float16, shape=depth_shape)
                 if with_depth else None)
        for i in tqdm(range(count), desc=description, unit="img", leave=False, disable=count < 50):
            image, depth_i = load(i)
            if tuple(image.shape[:2]) != tuple(per_sample[i]):
                raise ValueError(f"cache item {i} is {image.shape[1]}x{image.shape[0]}, expected "
                                 f"{per_sample[i][1]}x{per_sample[i][0]}")
            if uniform:
                rgb[i] = image
            else:
                rgb[offsets[i]:offsets[i + 1]] = image.reshape(-1, 3)
            if depth is not None:
                if uniform:
                    depth[i] = depth_i
                else:
                    depth[offsets[i]:offsets[i + 1]] = np.asarray(depth_i).reshape(-1)
        rgb.flush()
        del rgb
        if not uniform:
            np.save(self.folder / "shapes.npy", np.asarray(per_sample, dtype=np.int64).reshape(-1, 2))
        else:
            (self.folder / "shapes.npy").unlink(missing_ok=True)
        os.replace(tmp_rgb, self.folder / "rgb.npy")
        if depth is not None:
            depth.flush()
            del depth
            os.replace(tmp_depth, self.folder / "depth.npy")
        shape = list(per_sample[0]) if uniform and count else None  # (height, width)
        atomic_write_json(self.folder / "done.json", {"count": count, "shape": shape, "depth": with_depth})

    def read(self, index: int) -> tuple[np.ndarray, np.ndarray | None]:
        """(rgb (h, w, 3) uint8, depth (h, w) float32 or None), opened lazily per process."""
        if self._rgb is None:
            self._rgb = np.load(self.folder / "rgb.npy", mmap_mode="r")
            depth_path = self.folder / "depth.npy"
            self._depth = np.load(depth_path, mmap_mode="r") if depth_path.is_file() else None
            shapes_path = self.folder / "shapes.npy"
            if self._rgb.ndim == 2 and shapes_path.is_file():
                self._shapes = np.load(shapes_path)
                self._offsets = np.concatenate([[0], np.cumsum(self._shapes[:, 0] * self._shapes[:, 1])])
        if self._offsets is None:
            depth = None if self._depth is None else np.asarray(self._depth[index], dtype=np.float32)
            return np.array(self._rgb[index]), depth
        start, stop = int(self._offsets[index]), int(self._offsets[index + 1])
        height, width = (int(v) for v in self._shapes[index])
        rgb = np.array(self._rgb[start:stop]).reshape(height, width, 3)
        depth = None if self._depth is None else np.asarray(self._depth[start:stop], dtype=np.float32).reshape(
            height, width)
        return rgb, depth

    def __getstate__(self) -> dict:
        # Memory maps are reopened in each worker rather than pickled.
        return {"folder": self.folder, "_rgb": None, "_depth": None, "_offsets": None, "_shapes": None}


def _per_sample_shapes(count: int, shapes: tuple[int, int] | Sequence[tuple[int, int]]) -> list[tuple[int, int]]:
    """One (h, w) per sample from either form ``build`` accepts."""
    if len(shapes) == 2 and all(isinstance(v, int | np.integer) for v in shapes):
        return [(int(shapes[0]), int(shapes[1]))] * count
    per_sample = [(int(h), int(w)) for h, w in shapes]
    if len(per_sample) != count:
        raise ValueError(f"cache build got {len(per_sample)} shapes for {count} samples")
    return per_sample
