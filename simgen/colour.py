"""Colour helpers: black-body colour temperature and HSV, as plain numpy."""

from __future__ import annotations

import colorsys

import numpy as np


def kelvin_to_rgb(kelvin: float) -> np.ndarray:
    """RGB (3,) in [0, 1], brightest channel 1, of a black body at ``kelvin`` (1000-40000 K).

    Uses a published polynomial fit of the Planckian locus in sRGB (Tanner Helland's), which
    is accurate to a few percent over the 2000-6500 K range the lights are drawn from.
    """
    t = float(kelvin) / 100.0
    if t <= 66.0:
        r = 255.0
        g = 99.4708025861 * np.log(t) - 161.1195681661
        b = 0.0 if t <= 19.0 else 138.5177312231 * np.log(t - 10.0) - 305.0447927307
    else:
        r = 329.698727446 * (t - 60.0) ** -0.1332047592
        g = 288.1221695283 * (t - 60.0) ** -0.0755148492
        b = 255.0
    rgb = np.clip(np.array([r, g, b], dtype=np.float64), 0.0, 255.0) / 255.0
    return rgb / rgb.max()


def hsv(h: float, s: float, v: float) -> np.ndarray:
    """HSV (each in [0, 1], hue wraps) to RGB (3,) in [0, 1]."""
    return np.array(colorsys.hsv_to_rgb(h % 1.0, float(np.clip(s, 0, 1)), float(np.clip(v, 0, 1))))
