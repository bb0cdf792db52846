"""Printed things mapped once (not tiled): paper sheets, book covers and household-object labels.

Text is drawn with cv2's Hershey fonts on a uint8 canvas (cv2 draws on 8-bit images only),
anti-aliased, and sized from the texture resolution so lines stay legible-looking at the
size a sheet or a cover has in the image. The words are random letters: text-like print
with no content to learn.
"""

from __future__ import annotations

import numpy as np

from simgen.colour import hsv

from .base import fill, full, grain, grid, ink, periodic_noise, split_integer, split_uniform, to_uint8, words


def _paper_colour(rng, split) -> np.ndarray:
    return hsv(split_uniform(rng, 0.05, 0.2, split), split_uniform(rng, 0.0, 0.08, split),
               split_uniform(rng, 0.88, 1.0, split))


def _fit_text(text: str, font: int, scale: float, width_px: int) -> str:
    """Trim ``text`` at a word boundary so it fits ``width_px`` (a printed line stops at the margin)."""
    import cv2

    while text and cv2.getTextSize(text, font, scale, 1)[0][0] > width_px:
        text = text.rsplit(" ", 1)[0] if " " in text else ""
    return text


def paper_printed(rng, res, split):
    """A printed sheet: white/cream page, margins, a heading and justified-looking lines of text."""
    import cv2

    img = to_uint8(fill(res, _paper_colour(rng, split)) * grain(rng, res, 0.03))
    ink_colour = ink(hsv(rng.random(), rng.uniform(0, 0.3), rng.uniform(0.0, 0.25)))
    scale = split_uniform(rng, 0.3, 0.55, split) * res / 512
    font = cv2.FONT_HERSHEY_SIMPLEX
    line_h = max(4, int(cv2.getTextSize("Ag", font, scale, 1)[0][1] * split_uniform(rng, 1.7, 2.4, split)))
    margin = int(res * rng.uniform(0.07, 0.14))
    width = res - 2 * margin
    head_scale = scale * 1.8
    y = margin + int(line_h * 1.2)
    cv2.putText(img, _fit_text(words(rng, 4, True), cv2.FONT_HERSHEY_DUPLEX, head_scale, width), (margin, y),
                cv2.FONT_HERSHEY_DUPLEX, head_scale, ink_colour, max(1, int(round(2 * scale))), cv2.LINE_AA)
    y += int(line_h * 1.8)
    while y < res - margin:
        if rng.random() < 0.1:  # paragraph break
            y += line_h
            continue
        line = _fit_text(words(rng, 14), font, scale, int(width * (1.0 if rng.random() < 0.85 else 0.5)))
        cv2.putText(img, line, (margin, y), font, scale, ink_colour, 1, cv2.LINE_AA)
        y += line_h
    return img.astype(np.float32) / 255.0


def paper_ruled(rng, res, split):
    """A ruled notebook page with a red margin line and handwritten-looking lines on the rules."""
    import cv2

    _, yy = grid(res)
    img = fill(res, _paper_colour(rng, split)) * grain(rng, res, 0.03)
    n = split_integer(rng, 14, 32, split)
    rule = hsv(split_uniform(rng, 0.5, 0.7, split), 0.4, 0.85)
    on_rule = ((yy * n) % 1.0) < max(1.0, res / 400) / (res / n)
    img[on_rule[:, 0]] = rule
    x_margin = int(res * 0.12)
    img[:, x_margin:x_margin + max(1, res // 300)] = hsv(0.98, 0.6, 0.9)
    img = to_uint8(img)
    pen = ink(hsv(rng.uniform(0.55, 0.7), rng.uniform(0.4, 0.9), rng.uniform(0.2, 0.5)))
    font = cv2.FONT_HERSHEY_SCRIPT_SIMPLEX
    scale = 0.6 * (res / n) / 22
    for k in range(2, int(n * rng.uniform(0.3, 0.9))):
        y = int(k * res / n - 0.15 * res / n)
        line = _fit_text(words(rng, 8), font, scale, int(res * rng.uniform(0.4, 0.84)))
        cv2.putText(img, line, (x_margin + 6, y), font, scale, pen, 1, cv2.LINE_AA)
    return img.astype(np.float32) / 255.0


def book_cover(rng, res, split):
    """A book cover: cloth or printed colour, a title and author in fitted lines, a band or frame."""
    import cv2

    xx, yy = grid(res)
    body = hsv(split_uniform(rng, 0, 1, split), split_uniform(rng, 0.2, 0.9, split),
               split_uniform(rng, 0.2, 0.9, split))
    img = fill(res, body) * (0.92 + 0.08 * periodic_noise(rng, res, 16))[..., None] * grain(rng, res, 0.04)
    accent = hsv(rng.random(), rng.uniform(0.0, 0.8), rng.uniform(0.6, 1.0))
    style = rng.integers(3)
    if style == 0:    # horizontal band
        y0 = rng.uniform(0.5, 0.7)
        img[((yy > y0) & (yy < y0 + rng.uniform(0.08, 0.2)))[:, 0]] = accent
    elif style == 1:  # frame
        w = rng.uniform(0.02, 0.04)
        inside = (np.abs(xx - 0.5) < 0.46) & (np.abs(yy - 0.5) < 0.46)
        frame = inside & ((np.abs(xx - 0.5) > 0.46 - w) | (np.abs(yy - 0.5) > 0.46 - w))
        img[frame] = accent
    img = to_uint8(img)
    text = ink(accent if style != 0 else np.where(body.mean() > 0.5, 0.08, 0.95) * np.ones(3))
    font = [cv2.FONT_HERSHEY_TRIPLEX, cv2.FONT_HERSHEY_DUPLEX, cv2.FONT_HERSHEY_COMPLEX][rng.integers(3)]
    width = int(res * 0.78)
    y = int(res * 0.12)
    for words_n, size in ((2, 1.25), (2, 1.0)):   # title lines
        line = words(rng, words_n).upper()
        scale = size * res / 512
        line = _fit_text(line, font, scale, width) or line.split(" ")[0]
        (tw, th), _ = cv2.getTextSize(line, font, scale, 2)
        y += int(th * 1.6)
        cv2.putText(img, line, ((res - tw) // 2, y), font, scale, text, max(1, int(2.2 * res / 512)), cv2.LINE_AA)
    author = words(rng, 2, True)
    scale = 0.6 * res / 512
    (tw, _), _ = cv2.getTextSize(author, font, scale, 1)
    cv2.putText(img, author, ((res - tw) // 2, int(res * 0.9)), font, scale, text, max(1, int(res / 512)),
                cv2.LINE_AA)
    return img.astype(np.float32) / 255.0


def object_texture(rng: np.random.Generator, res: int, split: str) -> np.ndarray:
    """Household-object look: a body colour, often with a printed label band, uint8 (res, res, 3)."""
    xx, yy = grid(res)
    body = hsv(split_uniform(rng, 0, 1, split), rng.uniform(0.2, 0.9), rng.uniform(0.3, 0.95))
    img = fill(res, body)
    if rng.random() < 0.6:
        y0, h = rng.uniform(0.2, 0.5), rng.uniform(0.2, 0.4)
        band = full((yy > y0) & (yy < y0 + h), res)
        img[band] = hsv(rng.random(), rng.uniform(0, 1), rng.uniform(0.5, 1))
        stripe = band & ((xx * rng.integers(2, 12)) % 1 < 0.3)
        img[stripe] = hsv(rng.random(), rng.uniform(0, 1), rng.uniform(0.1, 0.9))
    return to_uint8(img * grain(rng, res, 0.06))


PAPER_MAKERS = {"paper_printed": paper_printed, "paper_ruled": paper_ruled}
BOOK_MAKERS = {"book_cover": book_cover}
