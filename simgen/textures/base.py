"""Shared texture maths: the split draws, tileable noise, colour mixing, text drawing.

Everything works in float32 on (res, res[, 3]) arrays: textures are made per sample inside
a 1 s CPU budget, and float32 halves the memory traffic of float64 at no visible cost.
Pattern coordinates are ``i / res`` (see :func:`grid`), so a pattern with a whole number of
periods per side wraps without a seam when the texture is tiled with ``texrepeat``.
"""

from __future__ import annotations

import functools

import numpy as np

from simgen.colour import hsv

SPLITS = ("train", "test", "all")
SPLIT_BINS = 12
_LETTERS = "abcdefghijklmnopqrstuvwxyz"


def split_uniform(rng: np.random.Generator, low: float, high: float, split: str) -> float:
    """Uniform draw in [low, high) restricted to the split's interleaved bins (see package doc)."""
    if split == "all":
        bins = np.arange(SPLIT_BINS)
    else:
        bins = np.arange(0 if split == "train" else 1, SPLIT_BINS, 2)
    b = bins[rng.integers(len(bins))]
    u = (b + rng.random()) / SPLIT_BINS
    return low + (high - low) * u


def split_integer(rng: np.random.Generator, low: int, high: int, split: str) -> int:
    """Integer in [low, high] whose offset from ``low`` is even for train and odd for test.

    Why: seamless tiling needs whole pattern counts per texture, and rounding a
    :func:`split_uniform` draw would let neighbouring train and test bins round to the
    same integer. Interleaving the integers themselves keeps the splits disjoint.
    """
    values = np.arange(int(low), int(high) + 1)
    if split != "all":
        values = values[(values - int(low)) % 2 == (0 if split == "train" else 1)]
    return int(values[rng.integers(len(values))])


def grid(res: int) -> tuple[np.ndarray, np.ndarray]:
    """Texture coordinates as broadcastable vectors: xx (1, res) = column / res, yy (res, 1) = row / res.

    Why vectors: most patterns are separable (stripes, checks, bands), so building them
    from 1-D coordinates costs O(res) until the final combination; arithmetic between
    xx and yy broadcasts to (res, res) where a pattern needs both.
    """
    s = np.arange(res, dtype=np.float32) / np.float32(res)
    return s[None, :], s[:, None]


def grain(rng: np.random.Generator, res: int, amount: float) -> np.ndarray:
    """Per-texel fibre noise (res, res, 1) in [1 - amount, 1]: no surface is flat-coloured."""
    noise = rng.random((res, res, 1), dtype=np.float32)
    noise *= np.float32(-amount)
    noise += np.float32(1.0)
    return noise


@functools.lru_cache(maxsize=64)
def _lattice_lookup(res: int, cells: int, periodic: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per texel: lower and upper lattice index and the smooth-step weight of the upper one."""
    n = cells if periodic else cells + 1
    s = np.arange(res, dtype=np.float64) * (cells / res)
    i0 = np.floor(s).astype(np.intp)
    f = s - i0
    f = (f * f * (3 - 2 * f)).astype(np.float32)
    i0 %= n
    out = (i0, (i0 + 1) % n, f)
    for a in out:
        a.setflags(write=False)
    return out


def _interpolate(g: np.ndarray, res: int, cells: int, periodic: bool) -> np.ndarray:
    """Smooth-step interpolation of a lattice, separably: rows first (res, n), then columns (res, res).

    Gathers, not a matrix product: a threaded BLAS on a busy 2-core machine can cost
    10x its single-thread time, and this stays ~1 ms at 512.
    """
    i0, i1, f = _lattice_lookup(res, cells, periodic)
    rows = g[i0] + (g[i1] - g[i0]) * f[:, None]
    left = rows[:, i0]
    return left + (rows[:, i1] - left) * f[None, :]


def value_noise(rng: np.random.Generator, res: int, cells: int) -> np.ndarray:
    """Smooth value noise in [0, 1], (res, res), ``cells`` lattice cells per side (does not tile)."""
    g = rng.random((cells + 1, cells + 1)).astype(np.float32)
    return _interpolate(g, res, cells, False)


def periodic_noise(rng: np.random.Generator, res: int, cells: int) -> np.ndarray:
    """Tileable value noise in [0, 1], (res, res): the lattice wraps, so column 0 continues column res-1.

    Why: textures repeated with ``texrepeat`` (table, floor, wall) must not show a seam.
    """
    cells = max(1, int(cells))
    g = rng.random((cells, cells)).astype(np.float32)
    return _interpolate(g, res, cells, True)


@functools.lru_cache(maxsize=16)
def texel_checker(res: int, period: int = 2) -> np.ndarray:
    """(res, res) float32 in {0, 1}: 1 where (row + column) // (period / 2) is odd (plain weave, twill)."""
    idx = np.arange(res)
    out = (((idx[:, None] + idx[None, :]) // max(1, period // 2)) % 2).astype(np.float32)
    out.setflags(write=False)
    return out


def smooth_step(distance: np.ndarray, texels_per_unit: float) -> np.ndarray:
    """Anti-aliased inside mask (same shape, [0, 1]) from a signed distance (< 0 inside).

    Why: hard ``<`` masks alias into stair steps when a texel covers more than a pixel;
    a one-texel ramp keeps printed edges smooth at any magnification the bilinear
    texture filter gives them.
    """
    return np.clip(0.5 - distance * np.float32(texels_per_unit), 0.0, 1.0).astype(np.float32)


def periodic_delta(a: np.ndarray, centre: float) -> np.ndarray:
    """Signed toroidal difference ``a - centre`` wrapped to [-0.5, 0.5): shapes that cross an edge reappear."""
    return (a - np.float32(centre) + 0.5) % 1.0 - 0.5


def mix(c1: np.ndarray, c2: np.ndarray, m: np.ndarray) -> np.ndarray:
    """Per-texel blend of two RGB colours (3,) by ``m`` (res, res) in [0, 1]: (res, res, 3) float32."""
    c1 = np.asarray(c1, np.float32)
    c2 = np.asarray(c2, np.float32)
    m = np.asarray(m, np.float32)
    m = np.broadcast_to(m, (max(m.shape),) * 2)  # textures are square; a 1-D pattern spans the other axis
    return c1[None, None] + (c2 - c1)[None, None] * m[..., None]


def fill(res: int, colour: np.ndarray) -> np.ndarray:
    """A (res, res, 3) float32 image of one colour."""
    return np.broadcast_to(np.asarray(colour, np.float32), (res, res, 3)).copy()


def full(a: np.ndarray, res: int) -> np.ndarray:
    """A broadcastable pattern ((1, res), (res, 1) or (res, res)) as a (res, res) array."""
    return np.broadcast_to(a, (res, res))


def to_uint8(img: np.ndarray) -> np.ndarray:
    """Float RGB in [0, 1] to uint8, clipped and rounded (cv2's saturating cast: 5x numpy's clip-scale-cast)."""
    import cv2

    img = np.ascontiguousarray(img, dtype=np.float32)
    return cv2.convertScaleAbs(np.maximum(img, 0.0), alpha=255.0)


def ink(rgb: np.ndarray) -> tuple[int, int, int]:
    """An RGB colour in [0, 1] as the 8-bit tuple cv2's drawing calls take (they draw on uint8 only)."""
    return tuple(int(round(255 * float(np.clip(c, 0, 1)))) for c in rgb)


def words(rng: np.random.Generator, n: int, capitalise: bool = False) -> str:
    """Random pseudo-words: print that reads as text from afar without real content."""
    out = ["".join(_LETTERS[i] for i in rng.integers(0, 26, rng.integers(2, 9))) for _ in range(n)]
    return " ".join(w.capitalize() for w in out) if capitalise else " ".join(out)


def off_white(rng: np.random.Generator, split: str) -> np.ndarray:
    """White to cream RGB (3,): most real towels, sheets and tablecloth grounds."""
    return hsv(split_uniform(rng, 0.05, 0.16, split), split_uniform(rng, 0.0, 0.12, split),
               split_uniform(rng, 0.86, 1.0, split))


def accent(rng: np.random.Generator, split: str, saturation: tuple[float, float] = (0.4, 0.9),
           value: tuple[float, float] = (0.35, 0.85)) -> np.ndarray:
    """A printed or dyed colour (3,): any hue, split-binned."""
    return hsv(split_uniform(rng, 0.0, 1.0, split), split_uniform(rng, *saturation, split),
               split_uniform(rng, *value, split))
