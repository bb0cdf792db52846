"""Tags (cloth, background, configuration, clutter, lighting) parsed from dataset paths.

The real dataset encodes its factors in folder names (``bg=<name>/cloth=<name>``) and in
the image name (``image_<n>_view<V>_ls<L>_camera0``: configuration = V // 2, clutter when
V is odd, lighting = L). Tables group by these tags, and splits select by them.
"""

from __future__ import annotations

import re
from pathlib import PurePosixPath

#: Folder keys as they appear in the real dataset, mapped to tag names.
FOLDER_TAG_NAMES = {"bg": "background", "cloth": "cloth"}

_IMAGE_NAME = re.compile(r"image_(?P<index>\d+)_view(?P<view>\d+)_ls(?P<light>\d+)_camera(?P<camera>\d+)")

#: The tags every table can break results down by.
STANDARD_TAGS = ("cloth", "background", "configuration", "clutter", "lighting")


def parse_tags(relative_path: str) -> dict[str, str]:
    """Tags of one image from its path relative to the dataset root.

    ``bg=white_desk/cloth=big_towel/rgb/image_0000_view3_ls5_camera0.jpg`` gives
    background=white_desk, cloth=big_towel, configuration=1, clutter=yes, lighting=5.
    Unknown ``key=value`` folders are kept under their own key.
    """
    tags: dict[str, str] = {}
    path = PurePosixPath(relative_path)
    for part in path.parts[:-1]:
        if "=" in part:
            key, value = part.split("=", 1)
            tags[FOLDER_TAG_NAMES.get(key, key)] = value
    match = _IMAGE_NAME.search(path.stem)
    if match:
        view = int(match["view"])
        tags["configuration"] = str(view // 2)
        tags["clutter"] = "yes" if view % 2 == 1 else "no"
        tags["lighting"] = match["light"]
    return tags
