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
FLOOR_FAMILIES = ("floor_planks", "floor_tiles", "floor_carpet", "floor_concrete")
WALL_FAMILIES = ("wall_paint", "wall_stripes", "wall_pattern", "wall_brick")
PAPER_FAMILIES = ("paper_printed", "paper_ruled")
BOOK_FAMILIES = ("book_cover",)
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


def periodic_noise(rng: np.random.Generator, res: int, cells: int) -> np.ndarray:
    """Tileable value noise in [0, 1], (res, res): the lattice wraps, so column 0 continues column res-1.

    Why: textures repeated with ``texrepeat`` (table, floor, wall) must not show a seam.
    """
    cells = max(1, int(cells))
    g = rng.random((cells, cells))
    s = np.arange(res) * (cells / res)
    i0 = s.astype(int) % cells
    i1 = (i0 + 1) % cells
    f = s - np.floor(s)
    f = f * f * (3 - 2 * f)
    a, b = g[i0][:, i0], g[i0][:, i1]
    c, d = g[i1][:, i0], g[i1][:, i1]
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


# ----------------------------------------------------------------------------- room roles
_LETTERS = "abcdefghijklmnopqrstuvwxyz"


def _words(rng: np.random.Generator, n: int) -> str:
    """Random lower-case pseudo-words: print that reads as text from afar without real content."""
    return " ".join("".join(_LETTERS[i] for i in rng.integers(0, 26, rng.integers(2, 9))) for _ in range(n))


def _ink(rgb: np.ndarray) -> tuple[int, int, int]:
    """An RGB colour in [0, 1] as the 8-bit tuple cv2's drawing calls take (they draw on uint8 only)."""
    return tuple(int(round(255 * float(np.clip(c, 0, 1)))) for c in rgb)


def floor_planks(rng, res, split):
    """Wooden floor boards: whole boards per texture period, so the tile repeats seamlessly."""
    xx, yy = _grid(res)
    boards = int(round(split_uniform(rng, 3.0, 9.0, split)))
    row = np.floor(yy * boards)
    offset = rng.random(boards)[row.astype(int)]
    grain = 0.5 + 0.5 * np.sin(2 * np.pi * (yy * boards * rng.integers(3, 7) + 0.6 * periodic_noise(rng, res, 4)))
    hue = split_uniform(rng, 0.03, 0.13, split)
    light = hsv(hue, split_uniform(rng, 0.3, 0.7, split), split_uniform(rng, 0.45, 0.9, split))
    per_board = 0.85 + 0.3 * rng.random(boards)[row.astype(int)]
    img = _mix(light, light * 0.7, 0.6 * grain ** 2 + 0.4 * periodic_noise(rng, res, 32)) * per_board[..., None]
    gap = ((yy * boards) % 1.0 < 0.03) | (((xx + offset) % 1.0) < 0.006)
    img[gap] *= 0.55
    return img


def floor_tiles(rng, res, split):
    """Square ceramic tiles with grout lines; the tile count divides the texture so it tiles."""
    xx, yy = _grid(res)
    n = int(round(split_uniform(rng, 2.0, 8.0, split)))
    base = hsv(split_uniform(rng, 0, 1, split), split_uniform(rng, 0.0, 0.35, split),
               split_uniform(rng, 0.5, 0.95, split))
    cell = (np.floor(xx * n) + n * np.floor(yy * n)).astype(int)
    per_tile = 0.9 + 0.15 * rng.random(n * n)[cell]
    if rng.random() < 0.4:  # checkerboard of two tile colours
        per_tile = per_tile * np.where((np.floor(xx * n) + np.floor(yy * n)) % 2 == 0, 1.0, rng.uniform(0.4, 0.8))
    img = base[None, None] * per_tile[..., None] * (1 - 0.05 * periodic_noise(rng, res, 16))[..., None]
    grout = ((xx * n) % 1.0 < 0.025) | ((yy * n) % 1.0 < 0.025)
    img[grout] = hsv(rng.random(), 0.05, rng.uniform(0.4, 0.8))
    return img


def floor_carpet(rng, res, split):
    """Short-pile carpet: a base colour with dense fibre speckle and soft mottling."""
    base = hsv(split_uniform(rng, 0, 1, split), split_uniform(rng, 0.1, 0.6, split),
               split_uniform(rng, 0.25, 0.8, split))
    mottle = 0.85 + 0.3 * periodic_noise(rng, res, int(split_uniform(rng, 4, 16, split)))
    return base[None, None] * mottle[..., None] * _grain(rng, res, 0.35)


def floor_concrete(rng, res, split):
    """Grey screed or concrete: low-saturation mottled grey."""
    base = hsv(split_uniform(rng, 0, 1, split), split_uniform(rng, 0.0, 0.1, split),
               split_uniform(rng, 0.35, 0.8, split))
    n = 0.6 * periodic_noise(rng, res, 8) + 0.4 * periodic_noise(rng, res, 32)
    return base[None, None] * (0.8 + 0.35 * n)[..., None] * _grain(rng, res, 0.12)


def wall_paint(rng, res, split):
    """Painted wall: mostly light, with a faint roller texture."""
    base = hsv(split_uniform(rng, 0, 1, split), split_uniform(rng, 0.0, 0.35, split),
               split_uniform(rng, 0.65, 0.98, split))
    return base[None, None] * (0.95 + 0.05 * periodic_noise(rng, res, 24))[..., None] * _grain(rng, res, 0.04)


def wall_stripes(rng, res, split):
    """Striped wallpaper, a whole number of stripes per texture period."""
    xx, _ = _grid(res)
    n = int(round(split_uniform(rng, 3.0, 16.0, split)))
    width = split_uniform(rng, 0.2, 0.7, split)
    c1 = hsv(split_uniform(rng, 0, 1, split), split_uniform(rng, 0.1, 0.6, split), split_uniform(rng, 0.5, 0.95, split))
    c2 = c1 * rng.uniform(0.75, 0.95)
    return _mix(c1, c2, ((xx * n) % 1.0 < width).astype(np.float64)) * _grain(rng, res, 0.05)


def wall_pattern(rng, res, split):
    """Wallpaper with a repeated motif (dots or diamonds) on a lattice that divides the texture."""
    xx, yy = _grid(res)
    n = int(round(split_uniform(rng, 3.0, 12.0, split)))
    fx, fy = (xx * n) % 1.0 - 0.5, ((yy * n + 0.5 * (np.floor(xx * n) % 2)) % 1.0) - 0.5
    r = split_uniform(rng, 0.1, 0.35, split)
    m = (np.abs(fx) + np.abs(fy) < r) if rng.random() < 0.5 else (fx ** 2 + fy ** 2 < r * r)
    c1 = hsv(split_uniform(rng, 0, 1, split), split_uniform(rng, 0.05, 0.4, split),
             split_uniform(rng, 0.7, 0.98, split))
    c2 = hsv(rng.random(), rng.uniform(0.2, 0.8), rng.uniform(0.3, 0.8))
    return _mix(c1, c2, m.astype(np.float64)) * _grain(rng, res, 0.04)


def wall_brick(rng, res, split):
    """Running-bond brick with mortar, whole bricks per period so it tiles."""
    xx, yy = _grid(res)
    rows = int(round(split_uniform(rng, 6.0, 16.0, split)))
    rows += rows % 2  # the half-brick offset alternates, so an even row count tiles vertically
    cols = max(2, rows // 3)
    r = np.floor(yy * rows)
    u = (xx * cols + 0.5 * (r % 2)) % cols
    brick_id = (r * cols + np.floor(u)).astype(int)
    base = hsv(split_uniform(rng, 0.0, 0.08, split), split_uniform(rng, 0.35, 0.75, split),
               split_uniform(rng, 0.35, 0.75, split))
    per = 0.8 + 0.35 * rng.random(rows * cols)[brick_id]
    img = base[None, None] * per[..., None] * (0.85 + 0.3 * periodic_noise(rng, res, 32))[..., None]
    mortar = ((yy * rows) % 1.0 < 0.1) | ((u % 1.0) < 0.04)
    img[mortar] = hsv(0.1, 0.05, rng.uniform(0.55, 0.85))
    return img


def paper_printed(rng, res, split):
    """A printed sheet: white/cream page, margins, a heading and lines of (pseudo-)text."""
    import cv2

    paper = hsv(split_uniform(rng, 0.05, 0.2, split), split_uniform(rng, 0.0, 0.08, split),
                split_uniform(rng, 0.88, 1.0, split))
    img = _to_uint8(np.ones((res, res, 3)) * paper * _grain(rng, res, 0.03))
    ink = _ink(hsv(rng.random(), rng.uniform(0, 0.3), rng.uniform(0.0, 0.25)))
    scale = split_uniform(rng, 0.22, 0.45, split) * res / 256
    line_h = max(3, int(28 * scale))
    margin = int(res * rng.uniform(0.06, 0.14))
    y = margin + line_h
    cv2.putText(img, _words(rng, 3).title(), (margin, y), cv2.FONT_HERSHEY_DUPLEX, scale * 1.8, ink,
                max(1, int(2 * scale)), cv2.LINE_AA)
    y += int(line_h * 1.8)
    while y < res - margin:
        if rng.random() < 0.12:  # paragraph break
            y += line_h
            continue
        cv2.putText(img, _words(rng, 12), (margin, y), cv2.FONT_HERSHEY_SIMPLEX, scale, ink, 1, cv2.LINE_AA)
        y += line_h
    return img / 255.0


def paper_ruled(rng, res, split):
    """A ruled notebook page with a margin line and a few handwritten-looking lines."""
    import cv2

    _, yy = _grid(res)
    paper = hsv(split_uniform(rng, 0.05, 0.2, split), split_uniform(rng, 0.0, 0.1, split),
                split_uniform(rng, 0.88, 1.0, split))
    img = np.ones((res, res, 3)) * paper * _grain(rng, res, 0.03)
    n = int(round(split_uniform(rng, 14.0, 32.0, split)))
    rule = hsv(split_uniform(rng, 0.5, 0.7, split), 0.4, 0.85)
    img[(yy * n) % 1.0 < 0.06] = rule
    img[:, int(res * 0.12):int(res * 0.12) + max(1, res // 200)] = hsv(0.98, 0.6, 0.9)
    img = _to_uint8(img)
    ink = _ink(hsv(rng.uniform(0.55, 0.7), rng.uniform(0.4, 0.9), rng.uniform(0.2, 0.5)))
    for k in range(1, int(n * rng.uniform(0.2, 0.8))):
        y = int(k * res / n - 2)
        cv2.putText(img, _words(rng, 6), (int(res * 0.15), y), cv2.FONT_HERSHEY_SCRIPT_SIMPLEX,
                    0.5 * res / n / 20, ink, 1, cv2.LINE_AA)
    return img / 255.0


def book_cover(rng, res, split):
    """A book cover: a cloth/printed colour, a title, an author line and often a band or a frame."""
    import cv2

    xx, yy = _grid(res)
    body = hsv(split_uniform(rng, 0, 1, split), split_uniform(rng, 0.2, 0.9, split),
               split_uniform(rng, 0.2, 0.9, split))
    img = np.ones((res, res, 3)) * body * (0.92 + 0.08 * periodic_noise(rng, res, 16))[..., None]
    accent = hsv(rng.random(), rng.uniform(0.0, 0.8), rng.uniform(0.6, 1.0))
    style = rng.integers(3)
    if style == 0:  # horizontal band
        y0 = rng.uniform(0.15, 0.55)
        img[(yy > y0) & (yy < y0 + rng.uniform(0.1, 0.3))] = accent
    elif style == 1:  # frame
        w = rng.uniform(0.04, 0.08)
        frame = ((np.abs(xx - 0.5) > 0.5 - w - 0.02) | (np.abs(yy - 0.5) > 0.5 - w - 0.02)) & \
                (np.abs(xx - 0.5) < 0.5 - 0.02) & (np.abs(yy - 0.5) < 0.5 - 0.02)
        img[frame] = accent
    img = _to_uint8(img)
    text = _ink(accent if style != 0 else (1.0 - body))
    scale = res / 256
    for i, (words, size) in enumerate(((2, 1.2), (1, 1.0), (2, 0.6))):
        y = int(res * (0.25 + 0.12 * i)) if i < 2 else int(res * 0.88)
        cv2.putText(img, _words(rng, words).upper(), (int(res * 0.1), y), cv2.FONT_HERSHEY_TRIPLEX,
                    size * scale * 0.7, text, max(1, int(2 * scale)), cv2.LINE_AA)
    return img / 255.0


_TOWEL: dict[str, Callable] = {
    "plain_white": towel_plain_white, "plain_pastel": towel_plain_pastel, "checkered": towel_checkered,
    "stripes": towel_stripes, "waffle": towel_waffle, "linen": towel_linen,
}
_TABLE: dict[str, Callable] = {
    "wood": table_wood, "tablecloth": table_tablecloth, "plain_desk": table_plain_desk, "poster": table_poster,
}

_ROLES: dict[str, dict[str, Callable]] = {
    "floor": {"floor_planks": floor_planks, "floor_tiles": floor_tiles, "floor_carpet": floor_carpet,
              "floor_concrete": floor_concrete},
    "wall": {"wall_paint": wall_paint, "wall_stripes": wall_stripes, "wall_pattern": wall_pattern,
             "wall_brick": wall_brick},
    "paper": {"paper_printed": paper_printed, "paper_ruled": paper_ruled},
    "book": {"book_cover": book_cover},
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

    def _role(self, rng: np.random.Generator, role: str) -> tuple[str, np.ndarray]:
        makers = _ROLES[role]
        names = sorted(makers)
        family = names[rng.integers(len(names))]
        return family, _to_uint8(makers[family](rng, self.resolution, self.split))

    def floor(self, rng: np.random.Generator) -> tuple[str, np.ndarray]:
        """A floor texture (planks, tiles, carpet, concrete), seamless when tiled: (family, uint8 (H, W, 3))."""
        return self._role(rng, "floor")

    def wall(self, rng: np.random.Generator) -> tuple[str, np.ndarray]:
        """A wall texture (paint, striped or patterned wallpaper, brick), seamless when tiled."""
        return self._role(rng, "wall")

    def paper(self, rng: np.random.Generator) -> tuple[str, np.ndarray]:
        """A sheet of paper (printed text or a ruled page), mapped once onto a sheet, not tiled."""
        return self._role(rng, "paper")

    def book(self, rng: np.random.Generator) -> tuple[str, np.ndarray]:
        """A book cover with title lines, mapped once onto a cover, not tiled."""
        return self._role(rng, "book")


def make_family(kind: str, family: str, rng: np.random.Generator, res: int, split: str) -> np.ndarray:
    """One texture of a named family (``kind``: towel, table, floor, wall, paper, book), uint8 (res, res, 3)."""
    makers = {"towel": _TOWEL, "table": _TABLE, **_ROLES}[kind]
    return _to_uint8(makers[family](rng, res, split))
