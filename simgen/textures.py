"""Procedural texture families for towels, tables and clutter, with a held-out split.

Held-out rule (``split``): every parameter that sets a texture's look (hues, pattern
periods, stripe widths, lightness) is drawn by :func:`split_uniform`, which cuts the
parameter's range into 12 equal bins and draws only from the even bins for ``train`` and
only from the odd bins for ``test`` (``all`` uses every bin). So no test texture shares a
hue bin or a pattern period bin with any training texture, for every family. Images from
a user folder are split by file name: the first byte of the name's SHA-1 is even for
train and odd for test.

All generators return uint8 (H, W, 3) arrays and draw only from the generator they are
given, so a texture is a pure function of the sample's random stream.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable
from pathlib import Path

import numpy as np

from simgen.colour import hsv

SPLITS = ("train", "test", "all")
SPLIT_BINS = 12
TOWEL_FAMILIES = ("plain_white", "plain_pastel", "checkered", "stripes", "waffle", "linen")
TABLE_FAMILIES = ("wood", "tablecloth", "plain_desk", "poster")
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp")


def split_uniform(rng: np.random.Generator, low: float, high: float, split: str) -> float:
    """Uniform draw in [low, high) restricted to the split's interleaved bins (see module doc)."""
    if split == "all":
        bins = np.arange(SPLIT_BINS)
    else:
        bins = np.arange(0 if split == "train" else 1, SPLIT_BINS, 2)
    b = bins[rng.integers(len(bins))]
    u = (b + rng.random()) / SPLIT_BINS
    return low + (high - low) * u


def _grid(res: int) -> tuple[np.ndarray, np.ndarray]:
    yy, xx = np.mgrid[0:res, 0:res].astype(np.float64) / res
    return xx, yy


def _grain(rng: np.random.Generator, res: int, amount: float) -> np.ndarray:
    """Fine per-pixel fibre noise so no surface is perfectly flat-coloured: (res, res, 1)."""
    return 1.0 - amount * rng.random((res, res, 1))


def value_noise(rng: np.random.Generator, res: int, cells: int) -> np.ndarray:
    """Smooth value noise in [0, 1], (res, res), with ``cells`` lattice cells per side."""
    g = rng.random((cells + 1, cells + 1))
    s = np.linspace(0, cells, res, endpoint=False)
    i0 = s.astype(int)
    f = s - i0
    f = f * f * (3 - 2 * f)
    a, b = g[i0][:, i0], g[i0][:, i0 + 1]
    c, d = g[i0 + 1][:, i0], g[i0 + 1][:, i0 + 1]
    top = a + (b - a) * f[None, :]
    bottom = c + (d - c) * f[None, :]
    return top + (bottom - top) * f[:, None]


def _mix(c1: np.ndarray, c2: np.ndarray, m: np.ndarray) -> np.ndarray:
    return c1[None, None] * (1.0 - m[..., None]) + c2[None, None] * m[..., None]


def _to_uint8(img: np.ndarray) -> np.ndarray:
    return (np.clip(img, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)


# ----------------------------------------------------------------------------- towels
def towel_plain_white(rng, res, split):
    tint = split_uniform(rng, 0.0, 1.0, split)
    base = hsv(tint, split_uniform(rng, 0.0, 0.08, split), split_uniform(rng, 0.86, 1.0, split))
    return base[None, None] * _grain(rng, res, 0.18)


def towel_plain_pastel(rng, res, split):
    base = hsv(split_uniform(rng, 0.0, 1.0, split), split_uniform(rng, 0.2, 0.5, split),
               split_uniform(rng, 0.7, 0.95, split))
    return base[None, None] * _grain(rng, res, 0.2)


def towel_checkered(rng, res, split):
    xx, yy = _grid(res)
    n = split_uniform(rng, 3.0, 14.0, split)
    c1 = hsv(split_uniform(rng, 0, 1, split), split_uniform(rng, 0.4, 0.9, split), split_uniform(rng, 0.35, 0.8, split))
    c2 = hsv(rng.random(), rng.uniform(0.0, 0.1), rng.uniform(0.85, 1.0))
    m = ((np.floor(xx * n) + np.floor(yy * n)) % 2).astype(np.float64)
    return _mix(c1, c2, m) * _grain(rng, res, 0.15)


def towel_stripes(rng, res, split):
    xx, yy = _grid(res)
    period = split_uniform(rng, 0.04, 0.3, split)
    width = split_uniform(rng, 0.15, 0.6, split)
    coord = xx if rng.random() < 0.5 else yy
    m = (((coord / period) % 1.0) < width).astype(np.float64)
    c1 = hsv(split_uniform(rng, 0, 1, split), split_uniform(rng, 0.3, 0.9, split), split_uniform(rng, 0.4, 0.9, split))
    c2 = hsv(rng.random(), rng.uniform(0.0, 0.2), rng.uniform(0.8, 1.0))
    return _mix(c2, c1, m) * _grain(rng, res, 0.15)


def towel_waffle(rng, res, split):
    xx, yy = _grid(res)
    cells = split_uniform(rng, 12.0, 40.0, split)
    ridge = split_uniform(rng, 0.15, 0.35, split)
    fx, fy = (xx * cells) % 1.0, (yy * cells) % 1.0
    ridges = np.maximum(fx < ridge, fy < ridge).astype(np.float64)
    # pocket shading: darker towards each pocket's centre, like the recessed waffle cells
    pocket = 1.0 - 0.35 * np.sin(np.pi * fx) * np.sin(np.pi * fy) * (1 - ridges)
    base = hsv(split_uniform(rng, 0, 1, split), split_uniform(rng, 0.0, 0.45, split),
               split_uniform(rng, 0.75, 1.0, split))
    return base[None, None] * pocket[..., None] * _grain(rng, res, 0.1)


def towel_linen(rng, res, split):
    threads = int(split_uniform(rng, 40.0, 120.0, split))
    xs = np.arange(res) * threads // res
    warp = rng.normal(0, 1, threads)[xs]
    weft = rng.normal(0, 1, threads)[xs]
    over = ((xs[:, None] + xs[None, :]) % 2).astype(np.float64)  # plain weave: over-under
    shade = 0.5 + 0.07 * (warp[None, :] * over + weft[:, None] * (1 - over))
    slub = value_noise(rng, res, 8) * 0.12
    base = hsv(split_uniform(rng, 0.05, 0.6, split), split_uniform(rng, 0.05, 0.35, split),
               split_uniform(rng, 0.6, 0.95, split))
    return base[None, None] * (0.6 + 0.8 * (shade - slub)[..., None])


# ----------------------------------------------------------------------------- tables
def table_wood(rng, res, split):
    xx, yy = _grid(res)
    freq = split_uniform(rng, 6.0, 30.0, split)
    warp = value_noise(rng, res, 4) * rng.uniform(1.0, 3.0)
    rings = 0.5 + 0.5 * np.sin(2 * np.pi * (freq * yy + warp))
    fine = value_noise(rng, res, 64)
    hue = split_uniform(rng, 0.04, 0.12, split)
    light = hsv(hue, split_uniform(rng, 0.35, 0.7, split), split_uniform(rng, 0.55, 0.9, split))
    dark = light * rng.uniform(0.55, 0.75)
    return _mix(light, dark, 0.7 * rings ** 3 + 0.3 * fine)


def table_tablecloth(rng, res, split):
    xx, yy = _grid(res)
    n = split_uniform(rng, 4.0, 16.0, split)
    c1 = hsv(split_uniform(rng, 0, 1, split), split_uniform(rng, 0.5, 0.95, split), split_uniform(rng, 0.4, 0.9, split))
    c2 = hsv(rng.random(), rng.uniform(0.0, 0.15), rng.uniform(0.85, 1.0))
    style = rng.integers(3)
    if style == 0:  # gingham: half-tone where bands cross
        m = 0.5 * ((xx * n) % 1 < 0.5) + 0.5 * ((yy * n) % 1 < 0.5)
    elif style == 1:  # polka dots
        m = ((((xx * n) % 1 - 0.5) ** 2 + ((yy * n) % 1 - 0.5) ** 2) < rng.uniform(0.02, 0.1)).astype(np.float64)
    else:  # festive plaid with a thin accent line
        m = 0.6 * ((xx * n) % 1 < 0.3) + 0.4 * ((yy * n) % 1 < 0.3)
        m = np.maximum(m, (((xx + yy) * n * 0.5) % 1 < 0.05) * 1.0)
    return _mix(c2, c1, np.clip(m, 0, 1)) * _grain(rng, res, 0.08)


def table_plain_desk(rng, res, split):
    base = hsv(split_uniform(rng, 0, 1, split), split_uniform(rng, 0.0, 0.2, split),
               split_uniform(rng, 0.5, 0.98, split))
    smudge = 1.0 - 0.08 * value_noise(rng, res, 6)[..., None]
    return base[None, None] * smudge * _grain(rng, res, 0.04)


def table_poster(rng, res, split):
    xx, yy = _grid(res)
    img = np.ones((res, res, 3)) * hsv(split_uniform(rng, 0, 1, split), rng.uniform(0, 0.5), rng.uniform(0.6, 1.0))
    for _ in range(int(split_uniform(rng, 3, 15, split))):
        col = hsv(rng.random(), rng.uniform(0.3, 1.0), rng.uniform(0.2, 1.0))
        cx, cy, r = rng.random(), rng.random(), rng.uniform(0.05, 0.3)
        if rng.random() < 0.5:
            m = (np.abs(xx - cx) < r) & (np.abs(yy - cy) < r * rng.uniform(0.2, 1.0))
        else:
            m = (xx - cx) ** 2 + (yy - cy) ** 2 < r * r
        img[m] = col
    for _ in range(rng.integers(0, 6)):  # text-like bars
        y, x0 = rng.random(), rng.random() * 0.6
        m = (np.abs(yy - y) < 0.01) & (xx > x0) & (xx < x0 + rng.uniform(0.1, 0.4)) & ((xx * 120) % 1 < 0.7)
        img[m] = rng.uniform(0, 0.2)
    return img


# ----------------------------------------------------------------------------- clutter
def object_texture(rng: np.random.Generator, res: int, split: str) -> np.ndarray:
    """Household-object look: a body colour, often with a printed label band, uint8 (res, res, 3)."""
    xx, yy = _grid(res)
    body = hsv(split_uniform(rng, 0, 1, split), rng.uniform(0.2, 0.9), rng.uniform(0.3, 0.95))
    img = np.ones((res, res, 3)) * body
    if rng.random() < 0.6:
        y0, h = rng.uniform(0.2, 0.5), rng.uniform(0.2, 0.4)
        band = (yy > y0) & (yy < y0 + h)
        img[band] = hsv(rng.random(), rng.uniform(0, 1), rng.uniform(0.5, 1))
        stripe = band & ((xx * rng.integers(2, 12)) % 1 < 0.3)
        img[stripe] = hsv(rng.random(), rng.uniform(0, 1), rng.uniform(0.1, 0.9))
    return _to_uint8(img * _grain(rng, res, 0.06))


_TOWEL: dict[str, Callable] = {
    "plain_white": towel_plain_white, "plain_pastel": towel_plain_pastel, "checkered": towel_checkered,
    "stripes": towel_stripes, "waffle": towel_waffle, "linen": towel_linen,
}
_TABLE: dict[str, Callable] = {
    "wood": table_wood, "tablecloth": table_tablecloth, "plain_desk": table_plain_desk, "poster": table_poster,
}


def user_images(folder: str | Path, split: str) -> list[Path]:
    """Image files of a user folder that belong to ``split`` (rule in the module doc)."""
    path = Path(folder)
    if not path.is_dir():
        raise FileNotFoundError(f"textures.user_image_dir: folder not found: {path}")
    files = sorted(p for p in path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
    if split == "all":
        return files
    parity = 0 if split == "train" else 1
    return [p for p in files if hashlib.sha1(p.name.encode()).digest()[0] % 2 == parity]


def load_user_image(path: Path, res: int) -> np.ndarray:
    from PIL import Image

    try:
        with Image.open(path) as im:
            return np.asarray(im.convert("RGB").resize((res, res), Image.BILINEAR), dtype=np.uint8)
    except OSError as err:
        raise OSError(f"cannot read texture image {path}: {err}") from err


class TextureSource:
    """Draws named textures for one split; a texture is (family name, uint8 (res, res, 3))."""

    def __init__(self, split: str, resolution: int, towel_families: dict[str, float],
                 table_families: dict[str, float], user_image_dir: str | None = None,
                 user_image_probability: float = 0.0) -> None:
        self.split = split
        self.resolution = resolution
        self._towel = self._normalise(towel_families)
        self._table = self._normalise(table_families)
        self._user = user_images(user_image_dir, split) if user_image_dir else []
        self._user_p = user_image_probability if self._user else 0.0

    @staticmethod
    def _normalise(weights: dict[str, float]) -> tuple[list[str], np.ndarray]:
        names = sorted(weights)
        w = np.array([weights[n] for n in names], dtype=np.float64)
        return names, w / w.sum()

    def _draw(self, rng, table: tuple[list[str], np.ndarray], makers: dict[str, Callable]) -> tuple[str, np.ndarray]:
        if self._user_p > 0 and rng.random() < self._user_p:
            path = self._user[rng.integers(len(self._user))]
            return f"user:{path.name}", load_user_image(path, self.resolution)
        names, p = table
        family = names[rng.choice(len(names), p=p)]
        return family, _to_uint8(makers[family](rng, self.resolution, self.split))

    def towel(self, rng: np.random.Generator) -> tuple[str, np.ndarray]:
        return self._draw(rng, self._towel, _TOWEL)

    def table(self, rng: np.random.Generator) -> tuple[str, np.ndarray]:
        return self._draw(rng, self._table, _TABLE)

    def clutter(self, rng: np.random.Generator) -> tuple[str, np.ndarray]:
        return "object", object_texture(rng, self.resolution // 2, self.split)


def make_family(kind: str, family: str, rng: np.random.Generator, res: int, split: str) -> np.ndarray:
    """One texture of a named family (``kind`` is 'towel' or 'table'), uint8 (res, res, 3)."""
    makers = _TOWEL if kind == "towel" else _TABLE
    return _to_uint8(makers[family](rng, res, split))
