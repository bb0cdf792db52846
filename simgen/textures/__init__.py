"""Texture families for towels, tables, rooms and clutter, with a held-out split.

Held-out rule (``split``): every parameter that sets a texture's look (hues, pattern
periods, stripe widths, lightness, photo tints) is drawn by :func:`split_uniform`, which
cuts the parameter's range into 12 equal bins and draws only from the even bins for
``train`` and only from the odd bins for ``test`` (``all`` uses every bin); whole-number
counts (checks, boards, bricks per tile) use :func:`split_integer`, which interleaves the
integers themselves. So no test texture shares a hue bin or a pattern-period bin with any
training texture, for every family. Images (a user folder, and the bundled photos of the
``photo`` family) are split by file name: the first byte of the name's SHA-1 is even for
train and odd for test.

All generators draw only from the generator they are given, so a texture is a pure
function of the sample's random stream. Modules: ``base`` (split draws, tileable noise,
text), ``towel`` (towel families, hems, logos), ``surfaces`` (tiled table, floor and wall
covers), ``printed`` (paper, books, clutter labels), ``photo`` (scikit-image's bundled
photos), ``source`` (:class:`TextureSource`).
"""

from .base import SPLIT_BINS, SPLITS, periodic_noise, split_integer, split_uniform, value_noise
from .printed import object_texture
from .source import (
    BOOK_FAMILIES,
    FLOOR_FAMILIES,
    IMAGE_SUFFIXES,
    PAPER_FAMILIES,
    PHOTO,
    ROLE_FAMILIES,
    TABLE_FAMILIES,
    TOWEL_FAMILIES,
    WALL_FAMILIES,
    TextureSource,
    load_user_image,
    make_family,
    user_images,
)

__all__ = [
    "BOOK_FAMILIES", "FLOOR_FAMILIES", "IMAGE_SUFFIXES", "PAPER_FAMILIES", "PHOTO", "ROLE_FAMILIES", "SPLITS",
    "SPLIT_BINS", "TABLE_FAMILIES", "TOWEL_FAMILIES", "WALL_FAMILIES", "TextureSource", "load_user_image",
    "make_family", "object_texture", "periodic_noise", "split_integer", "split_uniform", "user_images",
    "value_noise",
]
