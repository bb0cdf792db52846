"""Tiled surfaces: table covers, floors and walls. Every one tiles without a seam.

These textures are repeated with ``texrepeat``, so each is periodic over the texture:
whole numbers of checks, boards, bricks and rings per side (drawn by
:func:`split_integer`), tileable noise (:func:`periodic_noise`) and shapes measured with
toroidal distances (:func:`periodic_delta`). ``tests/simgen/test_textures.py`` measures
the seam: the colour step across the wrap boundary against the step between neighbouring
texels inside.
"""

from __future__ import annotations

import numpy as np

from simgen.colour import hsv

from .base import (
    accent,
    fill,
    grain,
    grid,
    ink,
    mix,
    off_white,
    periodic_noise,
    smooth_step,
    split_integer,
    split_uniform,
    texel_checker,
    words,
)


def _band(coord: np.ndarray, n: int, width: float, res: int) -> np.ndarray:
    """Anti-aliased stripes: ``n`` per side, each ``width`` (fraction of its period) wide."""
    phase = (coord * n) % 1.0
    return smooth_step(np.abs(phase - 0.5) - width / 2, res / n)


# ----------------------------------------------------------------------------- tables
def table_wood(rng, res, split):
    """Wooden table top: growth rings bent by tileable noise, fine grain, sometimes boards."""
    xx, yy = grid(res)
    rings = split_integer(rng, 4, 24, split)
    warp = periodic_noise(rng, res, 3) * np.float32(rng.uniform(0.8, 2.5))
    ring = 0.5 + 0.5 * np.sin(2 * np.pi * (rings * yy + warp))
    streak = periodic_noise(rng, res, 64)
    fibre = rng.random((res, 1), dtype=np.float32)  # fibres run along x: one value per row
    fibre = 0.5 * fibre + 0.5 * np.roll(fibre, 1, axis=0)
    hue = split_uniform(rng, 0.04, 0.12, split)
    light = hsv(hue, split_uniform(rng, 0.35, 0.7, split), split_uniform(rng, 0.5, 0.9, split))
    dark = light * rng.uniform(0.55, 0.75)
    img = mix(light, dark, 0.6 * ring * ring * ring + 0.25 * streak + 0.15 * fibre)
    if rng.random() < 0.5:  # boards: whole boards per period, joints slightly dark
        boards = split_integer(rng, 2, 6, split)
        # joints half a board away from the wrap, so the tile edge falls inside a board
        row = (np.floor(yy * boards + 0.5) % boards).astype(int)
        img *= (0.9 + 0.2 * rng.random(boards, dtype=np.float32))[row][..., None]
        img *= (1 - 0.35 * _band(yy, boards, 0.012 * boards, res))[..., None]
    return img


def table_tablecloth(rng, res, split):
    """Table cloth: gingham (green/red checked), polka dots, festive plaid or a plain dyed weave."""
    xx, yy = grid(res)
    n = split_integer(rng, 3, 16, split)
    c1 = accent(rng, split, (0.5, 0.95), (0.35, 0.9))
    c2 = off_white(rng, split)
    style = rng.integers(4)
    if style == 0:    # gingham: half tone on one band, full colour where the bands cross
        m = 0.5 * _band(xx, n, 0.5, res) + 0.5 * _band(yy, n, 0.5, res)
    elif style == 1:  # polka dots on a toroidal lattice
        r = split_uniform(rng, 0.12, 0.32, split)
        fx, fy = (xx * n) % 1.0 - 0.5, (yy * n) % 1.0 - 0.5
        m = smooth_step(np.hypot(fx, fy) - r, res / n)
    elif style == 2:  # festive plaid with a thin accent line
        m = 0.6 * _band(xx, n, 0.3, res) + 0.4 * _band(yy, n, 0.3, res)
        m = np.maximum(m, _band(xx + yy, n, 0.06, res))
    else:             # plain dyed cloth: the colour carries the weave only
        m = np.ones((res, res), np.float32)
    weave = 1 + 0.04 * (texel_checker(res, 2) - 0.5)
    return mix(c2, c1, np.clip(m, 0, 1)) * (weave * grain(rng, res, 0.08)[..., 0])[..., None]


def table_plain_desk(rng, res, split):
    """Plain desk (white, grey or coloured laminate) with soft smudges."""
    base = hsv(split_uniform(rng, 0, 1, split), split_uniform(rng, 0.0, 0.2, split),
               split_uniform(rng, 0.5, 0.98, split))
    smudge = 1.0 - 0.08 * periodic_noise(rng, res, 6)[..., None]
    return fill(res, base) * smudge * grain(rng, res, 0.04)


def table_poster(rng, res, split):
    """Printed poster or cover: flat colour fields, discs and boxes, text lines; edges anti-aliased.

    Shapes are drawn with cv2 (anti-aliased, sub-texel positions) at the 3 x 3 tile offsets,
    so one that crosses an edge continues on the other side and the texture tiles; text
    stays away from the edges.
    """
    import cv2

    canvas = np.empty((res, res, 3), np.uint8)
    canvas[:] = ink(hsv(split_uniform(rng, 0, 1, split), rng.uniform(0, 0.5), rng.uniform(0.6, 1.0)))
    shift = 4  # cv2 sub-pixel bits
    one = 1 << shift
    for _ in range(split_integer(rng, 3, 14, split)):
        col = ink(hsv(rng.random(), rng.uniform(0.3, 1.0), rng.uniform(0.2, 1.0)))
        cx, cy, r = rng.random() * res, rng.random() * res, rng.uniform(0.05, 0.3) * res
        box = rng.random() < 0.5
        aspect = rng.uniform(0.2, 1.0)
        for ox in (-res, 0, res):
            for oy in (-res, 0, res):
                x, y = cx + ox, cy + oy
                if x + r < 0 or x - r > res or y + r < 0 or y - r > res:
                    continue
                if box:
                    p0 = (int((x - r) * one), int((y - r * aspect) * one))
                    p1 = (int((x + r) * one), int((y + r * aspect) * one))
                    cv2.rectangle(canvas, p0, p1, col, -1, cv2.LINE_AA, shift)
                else:
                    cv2.circle(canvas, (int(x * one), int(y * one)), int(r * one), col, -1, cv2.LINE_AA, shift)
    for _ in range(rng.integers(0, 6)):  # lines of text, kept inside the poster
        scale = rng.uniform(0.4, 1.4) * res / 512
        y = int(rng.uniform(0.1, 0.9) * res)
        cv2.putText(canvas, words(rng, int(rng.integers(1, 4))), (int(rng.uniform(0.05, 0.3) * res), y),
                    cv2.FONT_HERSHEY_DUPLEX, scale, ink(np.full(3, rng.uniform(0, 0.2))), max(1, int(2 * scale)),
                    cv2.LINE_AA)
    return canvas.astype(np.float32) * np.float32(1 / 255)


# ----------------------------------------------------------------------------- floors
def floor_planks(rng, res, split):
    """Wooden floor boards in a staggered layout: whole boards per period, so the tile repeats."""
    xx, yy = grid(res)
    boards = split_integer(rng, 3, 9, split)
    row = (np.floor(yy * boards + 0.5) % boards).astype(int)   # joints away from the wrap
    offset = rng.random(boards, dtype=np.float32)[row]
    grain_lines = 0.5 + 0.5 * np.sin(2 * np.pi * (yy * boards * rng.integers(3, 7) + 0.6 * periodic_noise(rng, res, 4)))
    hue = split_uniform(rng, 0.03, 0.13, split)
    light = hsv(hue, split_uniform(rng, 0.3, 0.7, split), split_uniform(rng, 0.45, 0.9, split))
    per_board = 0.85 + 0.3 * rng.random(boards, dtype=np.float32)[row]
    img = mix(light, light * 0.7, 0.6 * grain_lines ** 2 + 0.4 * periodic_noise(rng, res, 32)) * per_board[..., None]
    joint = np.maximum(_band(yy, boards, 0.03, res), _band(xx + offset + 0.5, 1, 0.006, res))
    return img * (1 - 0.45 * joint[..., None])


def floor_tiles(rng, res, split):
    """Square ceramic tiles with grout lines; the tile count divides the texture so it tiles."""
    xx, yy = grid(res)
    n = split_integer(rng, 2, 8, split)
    base = hsv(split_uniform(rng, 0, 1, split), split_uniform(rng, 0.0, 0.35, split),
               split_uniform(rng, 0.5, 0.95, split))
    # grout lines half a tile away from the wrap, so the tile edge falls inside a tile
    ix, iy = (np.floor(xx * n + 0.5) % n).astype(int), (np.floor(yy * n + 0.5) % n).astype(int)
    per_tile = 0.9 + 0.15 * rng.random(n * n, dtype=np.float32)[ix + n * iy]
    if rng.random() < 0.4:  # checkerboard of two tile colours
        per_tile = per_tile * np.where((ix + iy) % 2 == 0, 1.0, rng.uniform(0.4, 0.8)).astype(np.float32)
    img = fill(res, base) * (per_tile * (1 - 0.05 * periodic_noise(rng, res, 16)))[..., None]
    grout = np.maximum(_band(xx, n, 0.03, res), _band(yy, n, 0.03, res))
    return mix(np.zeros(3), hsv(rng.random(), 0.05, rng.uniform(0.4, 0.8)), grout) + img * (1 - grout[..., None])


def floor_carpet(rng, res, split):
    """Short-pile carpet: a base colour with dense fibre speckle and soft mottling."""
    base = hsv(split_uniform(rng, 0, 1, split), split_uniform(rng, 0.1, 0.6, split),
               split_uniform(rng, 0.25, 0.8, split))
    mottle = 0.85 + 0.3 * periodic_noise(rng, res, split_integer(rng, 4, 16, split))
    return fill(res, base) * mottle[..., None] * grain(rng, res, 0.35)


def floor_concrete(rng, res, split):
    """Grey screed or concrete: low-saturation mottled grey."""
    base = hsv(split_uniform(rng, 0, 1, split), split_uniform(rng, 0.0, 0.1, split),
               split_uniform(rng, 0.35, 0.8, split))
    n = 0.6 * periodic_noise(rng, res, 8) + 0.4 * periodic_noise(rng, res, 32)
    return fill(res, base) * (0.8 + 0.35 * n)[..., None] * grain(rng, res, 0.12)


# ----------------------------------------------------------------------------- walls
def wall_paint(rng, res, split):
    """Painted wall: mostly light, with a faint roller texture."""
    base = hsv(split_uniform(rng, 0, 1, split), split_uniform(rng, 0.0, 0.35, split),
               split_uniform(rng, 0.65, 0.98, split))
    return fill(res, base) * (0.95 + 0.05 * periodic_noise(rng, res, 24))[..., None] * grain(rng, res, 0.04)


def wall_stripes(rng, res, split):
    """Striped wallpaper, a whole number of stripes per texture period."""
    xx, _ = grid(res)
    n = split_integer(rng, 3, 16, split)
    width = split_uniform(rng, 0.2, 0.7, split)
    c1 = hsv(split_uniform(rng, 0, 1, split), split_uniform(rng, 0.1, 0.6, split), split_uniform(rng, 0.5, 0.95, split))
    return mix(c1, c1 * rng.uniform(0.75, 0.95), _band(xx, n, width, res)) * grain(rng, res, 0.05)


def wall_pattern(rng, res, split):
    """Wallpaper with a repeated motif (dots or diamonds) on a lattice that divides the texture."""
    xx, yy = grid(res)
    n = 2 * split_integer(rng, 2, 6, split)  # even, so the half-drop offset tiles too
    fx = (xx * n) % 1.0 - 0.5
    fy = ((yy * n + 0.5 * (np.floor(xx * n) % 2)) % 1.0) - 0.5
    r = split_uniform(rng, 0.1, 0.35, split)
    d = (np.abs(fx) + np.abs(fy) - r) if rng.random() < 0.5 else (np.hypot(fx, fy) - r)
    c1 = hsv(split_uniform(rng, 0, 1, split), split_uniform(rng, 0.05, 0.4, split),
             split_uniform(rng, 0.7, 0.98, split))
    c2 = hsv(rng.random(), rng.uniform(0.2, 0.8), rng.uniform(0.3, 0.8))
    return mix(c1, c2, smooth_step(d, res / n)) * grain(rng, res, 0.04)


def wall_brick(rng, res, split):
    """Running-bond brick with mortar, whole bricks per period so it tiles."""
    xx, yy = grid(res)
    rows = 2 * split_integer(rng, 3, 8, split)  # the half-brick offset alternates: an even count tiles
    cols = max(2, rows // 3)
    r = np.floor(yy * rows + 0.5) % rows           # bed joints half a course away from the wrap
    u = (xx * cols + 0.5 * (r % 2) + 0.25) % cols  # head joints never on the wrap either
    brick_id = (r * cols + np.floor(u)).astype(int)
    base = hsv(split_uniform(rng, 0.0, 0.08, split), split_uniform(rng, 0.35, 0.75, split),
               split_uniform(rng, 0.35, 0.75, split))
    per = 0.8 + 0.35 * rng.random(rows * cols, dtype=np.float32)[brick_id]
    img = fill(res, base) * (per * (0.85 + 0.3 * periodic_noise(rng, res, 32)))[..., None]
    mortar = np.maximum(_band(yy, rows, 0.1, res), _band(u / cols + 0.5 / cols, cols, 0.04, res))
    return img * (1 - mortar[..., None]) + mix(np.zeros(3), hsv(0.1, 0.05, rng.uniform(0.55, 0.85)), mortar)


TABLE_MAKERS = {"wood": table_wood, "tablecloth": table_tablecloth, "plain_desk": table_plain_desk,
                "poster": table_poster}
FLOOR_MAKERS = {"floor_planks": floor_planks, "floor_tiles": floor_tiles, "floor_carpet": floor_carpet,
                "floor_concrete": floor_concrete}
WALL_MAKERS = {"wall_paint": wall_paint, "wall_stripes": wall_stripes, "wall_pattern": wall_pattern,
               "wall_brick": wall_brick}
