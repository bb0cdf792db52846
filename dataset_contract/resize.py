"""How an image of any size is brought to a configured size: one rule for every package.

Two modes, selected by the ``resize`` key of the data config (training) and the
evaluator's ``eval_resize`` (evaluation), so that the network input and the evaluation
resolution are derived the same way:

* ``stretch``: the paper's protocol. Every image becomes exactly (height, width) of the
  configured size, whatever its aspect (1920x1080 -> 768x768 squashes x by 0.4 and y by
  0.711). Fine when every image has the same aspect, as in ViCoS.
* ``short_side``: aspect preserved. The short side becomes the configured side and the
  long side follows, rounded to whole pixels (1920x1080 -> 1365x768, 910x512 -> 455x256
  at 256). A robot camera's 16:9 frame then keeps round things round, and a towel's
  corner angles are the ones the camera saw.

Sizes are (height, width) here, as in numpy shapes; the evaluation package, which speaks
(width, height), converts at its boundary.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

#: The resize modes, the paper's first.
RESIZE_MODES = ("stretch", "short_side")


def check_resize_mode(mode: str, key: str = "data.resize") -> str:
    """``mode`` if it is known, else a ValueError naming the config ``key``."""
    if mode not in RESIZE_MODES:
        raise ValueError(f"{key} must be one of {list(RESIZE_MODES)}, got {mode!r}")
    return mode


def short_side_of(size: int | Sequence[int], key: str = "data.size") -> int:
    """The side length a ``short_side`` resize aims at: an int, or a square (side, side).

    A non-square size has no meaning when the aspect comes from the image, so it is an
    error rather than a silent choice of one of its sides."""
    if isinstance(size, int):
        side = int(size)
    else:
        values = [int(v) for v in size]
        if len(values) != 2 or values[0] != values[1]:
            raise ValueError(f"{key}={list(values)}: resize mode short_side needs one side length (an int or a "
                             f"square size), not a rectangle")
        side = values[0]
    if side <= 0:
        raise ValueError(f"{key} must be positive, got {side}")
    return side


def resized_shape(shape: Sequence[int], size: int | Sequence[int], mode: str) -> tuple[int, int]:
    """(height, width) that an image of ``shape`` = (height, width) is resized to.

    ``size`` is an int or (height, width). ``stretch`` returns ``size``; ``short_side``
    scales both axes by side / min(height, width) and rounds half up, so the short side
    is exactly the side and the long side the nearest whole pixel (the per-axis factors
    then differ by less than half a pixel over the long side, and every mapping back uses
    the two integer sizes, so nothing is lost to the rounding)."""
    check_resize_mode(mode)
    height, width = (int(v) for v in shape)
    if height <= 0 or width <= 0:
        raise ValueError(f"image shape must be positive, got {height}x{width} (height x width)")
    if mode == "stretch":
        if isinstance(size, int):
            return int(size), int(size)
        out_h, out_w = (int(v) for v in size)
        return out_h, out_w
    side = short_side_of(size)
    scale = side / min(height, width)
    if height <= width:
        return side, max(side, int(math.floor(width * scale + 0.5)))
    return max(side, int(math.floor(height * scale + 0.5))), side
