"""Photographic textures from the sample images that scikit-image ships inside its wheel.

Source: the ``skimage/data`` folder of the scikit-image package (BSD-3-Clause code). Only
files that are bundled in the wheel (never downloaded) and whose scikit-image docstring
states a CC0 licence or public-domain / no-copyright status are used:

- surfaces, grey photos tinted per draw: ``brick.png`` (CC0, CC0Textures Bricks25),
  ``gravel.png`` (CC0, CC0Textures Gravel04), ``grass.png`` (CC0);
- prints for book covers: ``astronaut.png``, ``rocket.jpg``, ``hubble_deep_field.jpg``
  (NASA / SpaceX, public domain), ``coffee.png``, ``chelsea.png``, ``camera.png`` (CC0),
  ``coins.png`` (no known copyright restrictions);
- a photo of handwriting on paper: ``text.png`` (public domain).

The package is optional (extra ``photo_textures``). The files are read straight from the
installed package with Pillow, without importing scikit-image (its import costs ~0.5 s).
Without the package, the ``photo`` family falls back to the procedural families with one
logged warning.

Split: by file name, as for ``textures.user_image_dir`` (first byte of the name's SHA-1
even for train, odd for test); the tint, crop, scale and contrast are drawn with
:func:`split_uniform` on top. A role whose files all fall in the other split has no photo
for this split and falls back to procedural too.

Tiled surfaces are made seamless by blending the crop with copies of itself shifted by
half a period (first along x, then along y) under a weight that is zero at the edges,
with variance-preserving weights so the blend does not wash the contrast out.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.util
import logging
from pathlib import Path

import numpy as np

from simgen.colour import hsv

from .base import split_uniform

log = logging.getLogger(__name__)

PHOTO_PACKAGE = "skimage"
PHOTO_FAMILY = "photo"
SURFACE_FILES = {
    "table": ("gravel.png", "brick.png"),
    "floor": ("gravel.png", "brick.png", "grass.png"),
    "wall": ("brick.png",),
}
PRINT_FILES = ("astronaut.png", "rocket.jpg", "hubble_deep_field.jpg", "coffee.png", "chelsea.png",
               "camera.png", "coins.png")
PAPER_FILES = ("text.png",)
#: Tint ranges (hue, saturation) per grey surface photo: red-brown bricks, green grass, greyish stone.
_TINTS = {"brick.png": ((0.0, 0.09), (0.25, 0.6)), "grass.png": ((0.17, 0.33), (0.25, 0.6)),
          "gravel.png": ((0.0, 1.0), (0.0, 0.15))}


def in_split(name: str, split: str) -> bool:
    """The file-name rule shared with user images: SHA-1 first byte even = train, odd = test."""
    if split == "all":
        return True
    return hashlib.sha1(name.encode()).digest()[0] % 2 == (0 if split == "train" else 1)


@functools.lru_cache(maxsize=1)
def photo_folder() -> Path | None:
    """The installed package's sample-image folder, or None (warned once) when it is missing."""
    spec = importlib.util.find_spec(PHOTO_PACKAGE)
    folder = Path(next(iter(spec.submodule_search_locations))) / "data" if spec and \
        spec.submodule_search_locations else None
    if folder is None or not (folder / "brick.png").is_file():
        log.warning("photo textures unavailable (install the 'photo_textures' extra: scikit-image); "
                    "the 'photo' texture family falls back to procedural families")
        return None
    return folder


def available(files: tuple[str, ...], split: str) -> tuple[str, ...]:
    """The files of ``files`` that exist and belong to ``split`` (empty without the package)."""
    folder = photo_folder()
    if folder is None:
        return ()
    return tuple(f for f in files if in_split(f, split) and (folder / f).is_file())


@functools.lru_cache(maxsize=16)
def _load(name: str) -> np.ndarray:
    """A bundled photo as float32 (H, W, 3) in [0, 1]; decoded once per process."""
    from PIL import Image

    with Image.open(photo_folder() / name) as im:
        arr = np.asarray(im.convert("RGB"), dtype=np.float32) / 255.0
    arr.setflags(write=False)
    return arr


def _crop(rng: np.random.Generator, img: np.ndarray, res: int, split: str, zoom: tuple[float, float]) -> np.ndarray:
    """A random square crop (side ``zoom`` of the short side), random quarter turn and flip, resized to res."""
    import cv2

    h, w = img.shape[:2]
    side = int(min(h, w) * split_uniform(rng, *zoom, split))
    y0, x0 = rng.integers(0, h - side + 1), rng.integers(0, w - side + 1)
    out = img[y0:y0 + side, x0:x0 + side]
    out = np.rot90(out, int(rng.integers(4)))
    if rng.random() < 0.5:
        out = out[:, ::-1]
    interp = cv2.INTER_AREA if side > res else cv2.INTER_CUBIC
    return cv2.resize(np.ascontiguousarray(out), (res, res), interpolation=interp)


def make_seamless(img: np.ndarray) -> np.ndarray:
    """Blend ``img`` (res, res, C) with its half-period shifts so it tiles (see module doc)."""
    res = img.shape[0]
    t = np.arange(res, dtype=np.float32) / res
    w = np.sin(np.pi * t) ** 2  # 0 at the edges, 1 in the middle
    mean = img.mean(axis=(0, 1), keepdims=True)
    out = img - mean
    for axis in (1, 0):
        wa = (w[None, :] if axis == 1 else w[:, None])[..., None]
        shifted = np.roll(out, res // 2, axis=axis)
        out = (wa * out + (1 - wa) * shifted) / np.sqrt(wa ** 2 + (1 - wa) ** 2)
    return out + mean


def surface(rng: np.random.Generator, res: int, split: str, name: str) -> np.ndarray:
    """A tinted, seamless crop of a grey surface photo: float32 (res, res, 3)."""
    grey = _crop(rng, _load(name), res, split, (0.45, 1.0)).mean(axis=2, keepdims=True)
    grey = make_seamless(grey)
    contrast = split_uniform(rng, 0.7, 1.4, split)
    grey = 0.5 + contrast * (grey - grey.mean())
    hue, saturation = _TINTS.get(name, ((0.0, 1.0), (0.0, 0.15)))
    tint = hsv(split_uniform(rng, *hue, split), split_uniform(rng, *saturation, split),
               split_uniform(rng, 0.55, 1.0, split))
    return (grey * 2.0 * np.asarray(tint, np.float32)[None, None] * 0.85).astype(np.float32)


def print_image(rng: np.random.Generator, res: int, split: str, name: str) -> np.ndarray:
    """A crop of a colour or grey photo for a printed cover, colour balance jittered: (res, res, 3)."""
    img = _crop(rng, _load(name), res, split, (0.6, 1.0))
    gain = np.asarray([split_uniform(rng, 0.85, 1.15, split) for _ in range(3)], np.float32)
    return np.clip(img * gain, 0, 1)
