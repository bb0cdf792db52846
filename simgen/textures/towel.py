"""Towel textures: the families of the real ViCoS cloths plus the details real towels have.

A towel texture covers the whole cloth once (the cloth's UVs span 0..1, columns along the
towel's x side, rows along y), so patterns are laid out in metres on the towel's actual
size: checks stay square and a 1 cm hem is 1 cm on a small rag and on a big towel.

Every family is a base colour layout times a fine periodic *weave shading* (terry loops,
waffle pockets, plain or twill weave), because a towel seen from 0.8 m reads as a towel by
its texture, not by its colour. :func:`finish` then adds, each with its own probability,
a printed logo with a word, and a hemmed border (a denser band along the edges, in the
towel's colour or a contrasting one, with a fold shadow and a stitch line).

Cost: patterns are built from 1-D coordinates where they are separable, and the hem is
computed on the four border strips only, to keep a 384-texel towel near 5 ms.
"""

from __future__ import annotations

import numpy as np

from simgen.colour import hsv

from .base import (
    accent,
    fill,
    full,
    grain,
    mix,
    off_white,
    periodic_noise,
    smooth_step,
    split_integer,
    split_uniform,
    texel_checker,
    words,
)

#: Towel size assumed when the caller gives none (metres, x then y).
DEFAULT_SIZE_M = (0.35, 0.35)


def _coords(res: int, size_m: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
    """Texel-centre positions on the towel in metres: X (1, res) along columns, Y (res, 1) along rows."""
    s = (np.arange(res, dtype=np.float32) + np.float32(0.5)) / np.float32(res)
    return (s * np.float32(size_m[0]))[None, :], (s * np.float32(size_m[1]))[:, None]


# ----------------------------------------------------------------------------- weave shading
def terry(rng: np.random.Generator, res: int, strength: float = 1.0) -> np.ndarray:
    """Terry loop pile (res, res), mean ~1: dense per-loop speckle on small clumps of loops."""
    shade = rng.random((res, res), dtype=np.float32)
    shade *= np.float32(0.22 * strength)
    shade += periodic_noise(rng, res, max(4, res // 4)) * np.float32(0.06 * strength)
    shade += np.float32(1.0 - 0.14 * strength)
    return shade


def plain_weave(rng: np.random.Generator, res: int, amount: float) -> np.ndarray:
    """Plain over-under weave (res, res), mean ~1: a texel checker plus per-thread thickness streaks."""
    over = texel_checker(res, 2)
    warp = rng.normal(0, 1, (1, res)).astype(np.float32)
    weft = rng.normal(0, 1, (res, 1)).astype(np.float32)
    return 1.0 + amount * (0.5 * (over - 0.5) + 0.35 * (weft + (warp - weft) * over))


def twill(rng: np.random.Generator, res: int, amount: float) -> np.ndarray:
    """2/2 twill (res, res), mean ~1: the diagonal ribs of kitchen towels and tea towels."""
    weft = rng.normal(0, 1, (res, 1)).astype(np.float32)
    return 1.0 + amount * (texel_checker(res, 4) - 0.5 + 0.3 * weft)


def _dobby_band(rng, res, split, Y, sy) -> np.ndarray:
    """(res, 1) mask of woven bands across both ends of a bath towel, where the pile stops."""
    width = split_uniform(rng, 0.015, 0.05, split)
    start = split_uniform(rng, 0.03, 0.09, split)
    if sy <= 2 * (start + width):
        return np.zeros_like(Y)
    d = np.minimum(Y, sy - Y)
    return smooth_step(np.abs(d - start - width / 2) - width / 2, res / sy)


def _terry_towel(rng, res, split, size_m, base, band_probability) -> np.ndarray:
    _, Y = _coords(res, size_m)
    shade = terry(rng, res)
    if rng.random() < band_probability:
        band = _dobby_band(rng, res, split, Y, size_m[1])
        ribs = (0.9 + 0.06 * (np.arange(res) % 2)).astype(np.float32)[:, None]  # flat woven ribs, no loops
        shade = shade * (1 - band) + band * ribs
    return fill(res, base) * shade[..., None]


# ----------------------------------------------------------------------------- families
def towel_plain_white(rng, res, split, size_m=DEFAULT_SIZE_M):
    """White or off-white terry towel, often with woven dobby bands at the ends (big_towel, small_towel)."""
    return _terry_towel(rng, res, split, size_m, off_white(rng, split), 0.5)


def towel_plain_pastel(rng, res, split, size_m=DEFAULT_SIZE_M):
    """Pastel or mid-tone dyed terry towel."""
    base = hsv(split_uniform(rng, 0.0, 1.0, split), split_uniform(rng, 0.15, 0.5, split),
               split_uniform(rng, 0.65, 0.95, split))
    return _terry_towel(rng, res, split, size_m, base, 0.4)


def towel_checkered(rng, res, split, size_m=DEFAULT_SIZE_M):
    """Checked rag or kitchen towel: white ground and a dyed colour, solid checks or gingham."""
    X, Y = _coords(res, size_m)
    square = split_uniform(rng, 0.008, 0.05, split)
    light = off_white(rng, split)
    dark = accent(rng, split, value=(0.25, 0.8))
    bx = smooth_step(np.abs((X / square) % 2.0 - 1.0) - 0.5, res * square / size_m[0])
    by = smooth_step(np.abs((Y / square) % 2.0 - 1.0) - 0.5, res * square / size_m[1])
    if rng.random() < 0.5:   # solid checkerboard
        m = bx + by - 2 * bx * by
    else:                    # gingham: full colour where the dyed bands cross, half tone on one band
        m = 0.5 * bx + 0.5 * by
    shade = twill(rng, res, 0.05) * grain(rng, res, 0.06)[..., 0]
    return mix(light, dark, m) * shade[..., None]


def towel_stripes(rng, res, split, size_m=DEFAULT_SIZE_M):
    """Striped towel: all-over stripes, pin stripes, or stripe bands near both ends (tea towels)."""
    X, Y = _coords(res, size_m)
    along_y = rng.random() < 0.5
    c, side = (Y, size_m[1]) if along_y else (X, size_m[0])
    texels_per_m = res / side
    ground = off_white(rng, split) if rng.random() < 0.8 else accent(rng, split, (0.1, 0.4), (0.7, 0.95))
    ink_colour = accent(rng, split)
    style = rng.integers(3)
    if style == 0:    # all over
        period = split_uniform(rng, 0.01, 0.05, split)
        width = split_uniform(rng, 0.15, 0.55, split)
        phase = (c / period) % 1.0
        m = smooth_step(np.abs(phase - 0.5) - width / 2, texels_per_m * period)
    elif style == 1:  # pin stripes
        period = split_uniform(rng, 0.01, 0.04, split)
        width = split_uniform(rng, 0.0015, 0.004, split)
        m = smooth_step(np.abs((c % period) - period / 2) - width / 2, texels_per_m)
    else:             # bands of stripes near both ends
        count = split_integer(rng, 1, 4, split)
        width = split_uniform(rng, 0.004, 0.015, split)
        gap = split_uniform(rng, 0.004, 0.012, split)
        start = split_uniform(rng, 0.03, 0.08, split)
        d = np.minimum(c, side - c)
        m = np.zeros_like(d)
        for k in range(count):
            centre = start + k * (width + gap) + width / 2
            m = np.maximum(m, smooth_step(np.abs(d - centre) - width / 2, texels_per_m))
    weave = twill(rng, res, 0.05) * grain(rng, res, 0.05)[..., 0] if rng.random() < 0.5 else terry(rng, res, 0.7)
    return mix(ground, ink_colour, m) * weave[..., None]


def towel_waffle(rng, res, split, size_m=DEFAULT_SIZE_M):
    """Waffle-weave towel: square recessed pockets between raised ridges, lit from one side."""
    X, Y = _coords(res, size_m)
    cell = split_uniform(rng, 0.003, 0.009, split)
    fx, fy = (X / cell) % 1.0, (Y / cell) % 1.0
    sx, sy = np.sin(np.pi * fx), np.sin(np.pi * fy)
    relief = split_uniform(rng, 0.18, 0.35, split)
    # pocket depth (sx sy)^0.7 and the directional relief are separable: outer products of 1-D terms
    depth = (sx ** 0.7) * (sy ** 0.7)
    slope = np.cos(np.pi * fx) * sy + np.cos(np.pi * fy) * sx
    shade = (1.08 - relief * depth + 0.1 * slope) * grain(rng, res, 0.08)[..., 0]
    light = off_white(rng, split) if rng.random() < 0.75 else hsv(
        split_uniform(rng, 0, 1, split), split_uniform(rng, 0.1, 0.45, split), split_uniform(rng, 0.7, 0.95, split))
    return fill(res, light) * shade[..., None]


def towel_linen(rng, res, split, size_m=DEFAULT_SIZE_M):
    """Linen rag: natural flax or bleached, plain weave with slubs (thick uneven threads)."""
    if rng.random() < 0.5:
        base = hsv(split_uniform(rng, 0.07, 0.13, split), split_uniform(rng, 0.12, 0.35, split),
                   split_uniform(rng, 0.6, 0.9, split))
    else:
        base = off_white(rng, split)
    weave = plain_weave(rng, res, split_uniform(rng, 0.06, 0.14, split))
    weave -= 0.08 * periodic_noise(rng, res, 6)
    weave *= grain(rng, res, 0.05)[..., 0]
    return fill(res, base) * weave[..., None]


def towel_printed(rng, res, split, size_m=DEFAULT_SIZE_M):
    """Printed tea towel or napkin: a repeated small motif (dots, diamonds, rings) on an off-white ground."""
    X, Y = _coords(res, size_m)
    pitch = split_uniform(rng, 0.015, 0.06, split)
    radius = pitch * split_uniform(rng, 0.12, 0.35, split)
    fx = full((X / pitch) % 1.0 - 0.5, res)
    fy = ((Y / pitch) + 0.5 * (np.floor(X / pitch) % 2)) % 1.0 - 0.5
    shape = rng.integers(3)
    if shape == 0:
        dist = np.hypot(fx, fy) * pitch - radius
    elif shape == 1:
        dist = (np.abs(fx) + np.abs(fy)) * pitch - radius
    else:
        dist = np.abs(np.hypot(fx, fy) * pitch - radius) - radius * 0.3
    m = smooth_step(dist, res / size_m[0])
    shade = plain_weave(rng, res, 0.05) * grain(rng, res, 0.05)[..., 0]
    return mix(off_white(rng, split), accent(rng, split), m) * shade[..., None]


TOWEL_MAKERS = {
    "plain_white": towel_plain_white, "plain_pastel": towel_plain_pastel, "checkered": towel_checkered,
    "stripes": towel_stripes, "waffle": towel_waffle, "linen": towel_linen, "printed": towel_printed,
}


# ----------------------------------------------------------------------------- details
def _logo_patch(rng: np.random.Generator, px: int, colour: np.ndarray) -> np.ndarray:
    """A square RGBA float patch (px, px, 4): a simple emblem above a short word, anti-aliased."""
    import cv2

    canvas = np.zeros((px, px), np.uint8)
    c = px // 2
    kind = rng.integers(4)
    r = int(px * rng.uniform(0.2, 0.3))
    centre = (c, int(px * 0.38))
    if kind == 0:
        cv2.circle(canvas, centre, r, 255, -1, cv2.LINE_AA)
    elif kind == 1:
        cv2.circle(canvas, centre, r, 255, max(2, px // 24), cv2.LINE_AA)
    else:
        n = 4 if kind == 2 else 10   # diamond or star
        ang = np.arange(n) * 2 * np.pi / n - np.pi / 2
        rad = np.where(np.arange(n) % 2 == 0, r, r * (0.45 if n == 10 else 1.0))
        pts = np.stack([centre[0] + rad * np.cos(ang), centre[1] + rad * np.sin(ang)], 1).astype(np.int32)
        cv2.fillPoly(canvas, [pts], 255, cv2.LINE_AA)
    text = words(rng, 1).upper()[:6]
    font = [cv2.FONT_HERSHEY_DUPLEX, cv2.FONT_HERSHEY_TRIPLEX, cv2.FONT_HERSHEY_SIMPLEX][rng.integers(3)]
    thick = max(1, px // 40)
    (tw, th), _ = cv2.getTextSize(text, font, 1.0, thick)
    scale = min(0.85 * px / max(tw, 1), 0.22 * px / max(th, 1))
    (tw, th), _ = cv2.getTextSize(text, font, scale, thick)
    cv2.putText(canvas, text, ((px - tw) // 2, int(px * 0.9)), font, scale, 255, thick, cv2.LINE_AA)
    alpha = canvas.astype(np.float32) / 255.0
    return np.concatenate([np.broadcast_to(colour.astype(np.float32), (px, px, 3)), alpha[..., None]], axis=2)


def add_logo(rng: np.random.Generator, img: np.ndarray, size_m: tuple[float, float], split: str,
             margin_m: float) -> np.ndarray:
    """Composite a printed logo near a corner or the middle of one end; the weave shows through the print."""
    import cv2

    res = img.shape[0]
    side_m = split_uniform(rng, 0.04, 0.09, split)
    w = max(8, int(round(res * side_m / size_m[0])))
    h = max(8, int(round(res * side_m / size_m[1])))
    if w >= res - 4 or h >= res - 4:
        return img
    colour = accent(rng, split, (0.3, 1.0), (0.1, 0.8))
    patch = cv2.resize(_logo_patch(rng, 128, colour), (w, h), interpolation=cv2.INTER_AREA)
    mx = int(res * (margin_m + 0.015) / size_m[0])
    my = int(res * (margin_m + 0.015) / size_m[1])
    place = rng.integers(3)
    x0 = int(np.clip([mx, res - mx - w, (res - w) // 2][place], 0, res - w))
    y0 = int(np.clip([my, res - my - h, res - my - h][place], 0, res - h))
    region = img[y0:y0 + h, x0:x0 + w]
    lum = region @ np.array([0.299, 0.587, 0.114], np.float32)
    shade = (lum / max(float(lum.mean()), 1e-3))[..., None]  # print follows the fabric's relief
    a = patch[..., 3:4]
    img[y0:y0 + h, x0:x0 + w] = region * (1 - a) + patch[..., :3] * shade * a
    return img


def add_hem(rng: np.random.Generator, img: np.ndarray, size_m: tuple[float, float], split: str) -> tuple[
        np.ndarray, float]:
    """A hemmed border: a folded band along the edges, denser and darker, with a fold shadow and stitches.

    Hems run along all four edges, or along the two ends (rows) with narrow selvedges on
    the sides. The band keeps the towel's ground colour (slightly darker) or takes a
    contrasting one. Only the four border strips are computed. Returns the image (changed
    in place) and the hem width in metres.
    """
    res = img.shape[0]
    X, Y = _coords(res, size_m)
    width = split_uniform(rng, 0.006, 0.02, split)
    side_width = width if rng.random() < 0.6 else split_uniform(rng, 0.002, 0.004, split)
    if rng.random() < 0.35:
        colour = accent(rng, split, (0.3, 0.9), (0.3, 0.85))
    else:  # the ground colour (the light one of a checked or striped towel), a little darker
        ground = np.percentile(img[::4, ::4].reshape(-1, 3), 80, axis=0).astype(np.float32)
        colour = ground * np.float32(split_uniform(rng, 0.86, 0.96, split))
    colour = np.asarray(colour, np.float32)
    texels_per_m = res / max(size_m)
    reach = width + 0.004   # band plus its fold shadow
    ky = min(res // 2, int(np.ceil(reach / size_m[1] * res)) + 2)
    kx = min(res // 2, int(np.ceil((max(side_width, 0.0) + 0.004) / size_m[0] * res)) + 2)
    regions = [(slice(0, ky), slice(0, res)), (slice(res - ky, res), slice(0, res)),
               (slice(ky, res - ky), slice(0, kx)), (slice(ky, res - ky), slice(res - kx, res))]
    for rows, cols in regions:
        x, y = X[:, cols], Y[rows, :]
        dx, dy = np.minimum(x, size_m[0] - x), np.minimum(y, size_m[1] - y)
        dist = np.minimum(dx - side_width, dy - width)           # metres, < 0 inside the hem
        band = smooth_step(dist, texels_per_m)
        # denser weave: fine ribs parallel to the nearest edge, one every ~1.6 texels
        edge_d = np.minimum(dx * (res / size_m[0]), dy * (res / size_m[1]))
        ribs = 0.94 + 0.06 * np.cos(np.float32(2 * np.pi / 1.6) * edge_d)
        # the fold casts a thin shadow just inside the band; a dashed stitch line runs along it
        inner = smooth_step(np.abs(dist) - 0.0012, texels_per_m) * (1 - band)
        along = np.where(dx - side_width < dy - width, y, x) * np.float32(texels_per_m)
        stitches = smooth_step(np.abs(dist + 0.35 * width) - 0.0006, texels_per_m) * ((along / 4.0) % 1.0 < 0.6)
        stitches = stitches * band
        patch = img[rows, cols]
        hem = colour * (ribs * (1 - 0.06 * rng.random(ribs.shape, dtype=np.float32)))[..., None]
        out = patch + (hem - patch) * band[..., None]
        img[rows, cols] = out * ((1 - 0.25 * inner) * (1 - 0.3 * stitches))[..., None]
    return img, float(width)


def finish(rng: np.random.Generator, img: np.ndarray, size_m: tuple[float, float], split: str,
           hem_probability: float, logo_probability: float) -> tuple[np.ndarray, dict]:
    """Towel details on top of a family's base: a logo, then a hem. Returns the image and what was added.

    ``rng`` is a child stream used only here, so the base texture is the same with or
    without details (the hem test relies on this).
    """
    hem_m = None
    logo = bool(rng.random() < logo_probability)
    has_hem = bool(rng.random() < hem_probability)
    if logo:
        img = add_logo(rng, img, size_m, split, 0.02 if has_hem else 0.0)
    if has_hem:
        img, hem_m = add_hem(rng, img, size_m, split)
    return img, dict(logo=logo, hem_m=hem_m)
