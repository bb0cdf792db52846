"""TextureSource: one object that draws every texture role of a sample for one split."""

from __future__ import annotations

import hashlib
from collections.abc import Callable
from pathlib import Path

import numpy as np

from simgen.config import ConfigError

from . import photo
from .base import SPLITS, to_uint8
from .printed import BOOK_MAKERS, PAPER_MAKERS, book_cover, object_texture
from .surfaces import FLOOR_MAKERS, TABLE_MAKERS, WALL_MAKERS
from .towel import DEFAULT_SIZE_M, TOWEL_MAKERS, finish

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp")
PHOTO = photo.PHOTO_FAMILY
TOWEL_FAMILIES = tuple(TOWEL_MAKERS)
TABLE_FAMILIES = (*TABLE_MAKERS, PHOTO)
FLOOR_FAMILIES = (*FLOOR_MAKERS, PHOTO)
WALL_FAMILIES = (*WALL_MAKERS, PHOTO)
PAPER_FAMILIES = (*PAPER_MAKERS, PHOTO)
BOOK_FAMILIES = (*BOOK_MAKERS, PHOTO)
ROLE_FAMILIES = {"towel": TOWEL_FAMILIES, "table": TABLE_FAMILIES, "floor": FLOOR_FAMILIES,
                 "wall": WALL_FAMILIES, "paper": PAPER_FAMILIES, "book": BOOK_FAMILIES}
#: Default family weights of the room roles (TexturesConfig carries the same).
DEFAULT_ROLE_WEIGHTS = {
    "floor": {"floor_planks": 1.0, "floor_tiles": 1.0, "floor_carpet": 1.0, "floor_concrete": 1.0, PHOTO: 1.5},
    "wall": {"wall_paint": 2.0, "wall_stripes": 1.0, "wall_pattern": 1.0, "wall_brick": 1.0, PHOTO: 1.0},
    "paper": {"paper_printed": 2.0, "paper_ruled": 1.0, PHOTO: 0.5},
    "book": {"book_cover": 2.0, PHOTO: 1.0},
}


def user_images(folder: str | Path, split: str) -> list[Path]:
    """Image files of a user folder that belong to ``split`` (rule in the package doc)."""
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


def _photo_maker(role: str) -> tuple[tuple[str, ...], Callable]:
    """The files of a role's ``photo`` family and the function that makes a texture from one."""
    if role in photo.SURFACE_FILES:
        return photo.SURFACE_FILES[role], photo.surface
    if role == "paper":
        def paper(rng, res, split, name):
            img = photo.print_image(rng, res, split, name)
            return np.clip(0.25 + 0.85 * img / max(float(np.percentile(img, 90)), 1e-3), 0, 1)
        return photo.PAPER_FILES, paper

    def book(rng, res, split, name):
        cover = book_cover(rng, res, split)
        y0, y1, x0, x1 = int(0.4 * res), int(0.82 * res), int(0.12 * res), int(0.88 * res)
        inner = photo.print_image(rng, max(x1 - x0, y1 - y0), split, name)
        cover[y0:y1, x0:x1] = inner[:y1 - y0, :x1 - x0]
        return cover
    return photo.PRINT_FILES, book


def make_family(kind: str, family: str, rng: np.random.Generator, res: int, split: str,
                size_m: tuple[float, float] | None = None) -> np.ndarray:
    """One texture of a named family (``kind``: towel, table, floor, wall, paper, book): uint8 (res, res, 3).

    Towels get no hem or logo here (see :meth:`TextureSource.towel_with_details`); ``size_m``
    is the towel's (x, y) size in metres. ``photo`` draws one of the role's photos of this
    split; without the photo package or without a photo of the role in this split it draws
    one of the role's procedural families instead, so every listed family always works.
    """
    if family == PHOTO:
        files, maker = _photo_maker(kind)
        names = photo.available(files, split)
        if names:
            return to_uint8(maker(rng, res, split, names[int(rng.integers(len(names)))]))
        procedural = [f for f in ROLE_FAMILIES[kind] if f != PHOTO]
        family = procedural[int(rng.integers(len(procedural)))]
    makers = {"towel": TOWEL_MAKERS, "table": TABLE_MAKERS, "floor": FLOOR_MAKERS, "wall": WALL_MAKERS,
              "paper": PAPER_MAKERS, "book": BOOK_MAKERS}[kind]
    if kind == "towel":
        return to_uint8(makers[family](rng, res, split, size_m or DEFAULT_SIZE_M))
    return to_uint8(makers[family](rng, res, split))


class TextureSource:
    """Draws named textures for one split; a texture is (family name, uint8 (H, W, 3)).

    Roles: ``towel`` (once over the cloth, with hems and logos), ``table``, ``floor`` and
    ``wall`` (tiled, seamless), ``paper`` and ``book`` (once over a sheet or a cover), and
    ``clutter``. A ``photo`` draw is named ``photo:<file>``; without the photo package, or
    without a photo of the role in this split, it falls back to the role's procedural
    families (same weights, renormalised).
    """

    def __init__(self, split: str, resolution: int, towel_families: dict[str, float],
                 table_families: dict[str, float], user_image_dir: str | None = None,
                 user_image_probability: float = 0.0, *, table_resolution: int | None = None,
                 room_resolution: int | None = None, floor_families: dict[str, float] | None = None,
                 wall_families: dict[str, float] | None = None, paper_families: dict[str, float] | None = None,
                 book_families: dict[str, float] | None = None, hem_probability: float = 0.0,
                 logo_probability: float = 0.0) -> None:
        if split not in SPLITS:
            raise ConfigError(f"config key 'textures.split' must be one of {SPLITS}, got {split!r}")
        self.split = split
        self.resolution = int(resolution)
        self.table_resolution = int(table_resolution or resolution)
        self.room_resolution = int(room_resolution or self.table_resolution)
        self.hem_probability = float(hem_probability)
        self.logo_probability = float(logo_probability)
        weights = {"towel": towel_families, "table": table_families,
                   "floor": floor_families or DEFAULT_ROLE_WEIGHTS["floor"],
                   "wall": wall_families or DEFAULT_ROLE_WEIGHTS["wall"],
                   "paper": paper_families or DEFAULT_ROLE_WEIGHTS["paper"],
                   "book": book_families or DEFAULT_ROLE_WEIGHTS["book"]}
        self._weights = {role: self._normalise(role, w) for role, w in weights.items()}
        self._user = user_images(user_image_dir, split) if user_image_dir else []
        self._user_p = user_image_probability if self._user else 0.0

    @classmethod
    def from_config(cls, cfg) -> TextureSource:
        """From a :class:`simgen.config.TexturesConfig`."""
        return cls(cfg.split, cfg.resolution, cfg.towel_families, cfg.table_families, cfg.user_image_dir,
                   cfg.user_image_probability, table_resolution=cfg.table_resolution,
                   room_resolution=cfg.room_resolution, floor_families=cfg.floor_families,
                   wall_families=cfg.wall_families, paper_families=cfg.paper_families,
                   book_families=cfg.book_families, hem_probability=cfg.hem_probability,
                   logo_probability=cfg.logo_probability)

    @staticmethod
    def _normalise(role: str, weights: dict[str, float]) -> tuple[list[str], np.ndarray]:
        key = f"textures.{role}_families"
        for name, w in weights.items():
            if name not in ROLE_FAMILIES[role]:
                raise ConfigError(f"config key '{key}.{name}': unknown family; choose from {ROLE_FAMILIES[role]}")
            if w < 0:
                raise ConfigError(f"config key '{key}.{name}' must be >= 0, got {w}")
        names = sorted(n for n, w in weights.items() if w > 0)
        if not names:
            raise ConfigError(f"config key '{key}' needs at least one positive weight")
        w = np.array([weights[n] for n in names], dtype=np.float64)
        return names, w / w.sum()

    def _pick(self, rng: np.random.Generator, role: str) -> tuple[str, str | None]:
        """(family, photo file or None); a photo draw without a usable file falls back to procedural."""
        names, p = self._weights[role]
        family = names[rng.choice(len(names), p=p)]
        if family != PHOTO:
            return family, None
        files = photo.available(_photo_maker(role)[0], self.split)
        if files:
            return family, files[rng.integers(len(files))]
        rest = [(n, q) for n, q in zip(names, p) if n != PHOTO]
        if not rest:
            raise ConfigError(f"config key 'textures.{role}_families' has only 'photo', and no photo texture is "
                              f"available for split {self.split!r}")
        q = np.array([q for _, q in rest])
        return rest[rng.choice(len(rest), p=q / q.sum())][0], None

    def _make(self, rng: np.random.Generator, role: str, res: int) -> tuple[str, np.ndarray]:
        family, file = self._pick(rng, role)
        if file is not None:
            return f"{PHOTO}:{file}", to_uint8(_photo_maker(role)[1](rng, res, self.split, file))
        return family, make_family(role, family, rng, res, self.split)

    def _user_image(self, rng: np.random.Generator, res: int) -> tuple[str, np.ndarray] | None:
        if self._user_p > 0 and rng.random() < self._user_p:
            path = self._user[rng.integers(len(self._user))]
            return f"user:{path.name}", load_user_image(path, res)
        return None

    def towel_with_details(self, rng: np.random.Generator, size_m: tuple[float, float] | None = None
                           ) -> tuple[str, np.ndarray, dict]:
        """A towel texture for a towel of ``size_m`` (x, y) metres, and its details (hem width, logo).

        Columns run along the towel's x side and rows along y, as uploaded to MuJoCo (rows
        flipped, so print reads correctly from above).
        """
        size_m = tuple(size_m) if size_m is not None else DEFAULT_SIZE_M
        user = self._user_image(rng, self.resolution)
        if user is not None:
            return (*user, dict(logo=False, hem_m=None))
        family, _ = self._pick(rng, "towel")
        detail_rng = np.random.default_rng(rng.integers(2 ** 63))
        img = TOWEL_MAKERS[family](rng, self.resolution, self.split, size_m)
        img, details = finish(detail_rng, img, size_m, self.split, self.hem_probability, self.logo_probability)
        # MuJoCo maps a flex's texture row 0 to v = 0 (the towel's y-min edge), which shows the
        # image upside down, i.e. mirrored, from above; flipping rows makes logos read right
        return family, to_uint8(img[::-1]), details

    def towel(self, rng: np.random.Generator, size_m: tuple[float, float] | None = None) -> tuple[str, np.ndarray]:
        """A towel texture (family, uint8 (res, res, 3)), laid out for ``size_m`` (x, y) metres."""
        family, img, _ = self.towel_with_details(rng, size_m)
        return family, img

    def table(self, rng: np.random.Generator) -> tuple[str, np.ndarray]:
        """A table cover, seamless when tiled: (family, uint8 (table_resolution, table_resolution, 3))."""
        user = self._user_image(rng, self.table_resolution)
        return user if user is not None else self._make(rng, "table", self.table_resolution)

    def clutter(self, rng: np.random.Generator) -> tuple[str, np.ndarray]:
        return "object", object_texture(rng, self.resolution // 2, self.split)

    def floor(self, rng: np.random.Generator, res: int | None = None) -> tuple[str, np.ndarray]:
        """A floor (planks, tiles, carpet, concrete, photo), seamless when tiled: (family, uint8 (H, W, 3)).

        ``res`` overrides ``room_resolution`` (texels per side) for this draw.
        """
        return self._make(rng, "floor", int(res or self.room_resolution))

    def wall(self, rng: np.random.Generator, res: int | None = None) -> tuple[str, np.ndarray]:
        """A wall (paint, striped or patterned wallpaper, brick, photo), seamless when tiled.

        ``res`` overrides ``room_resolution`` (texels per side) for this draw.
        """
        return self._make(rng, "wall", int(res or self.room_resolution))

    def paper(self, rng: np.random.Generator, res: int | None = None) -> tuple[str, np.ndarray]:
        """A sheet of paper (printed text, ruled page, photo of handwriting), mapped once onto a sheet.

        ``res`` overrides ``room_resolution`` (texels per side) for this draw.
        """
        return self._make(rng, "paper", int(res or self.room_resolution))

    def book(self, rng: np.random.Generator, res: int | None = None) -> tuple[str, np.ndarray]:
        """A book cover with title lines (or a photo panel), mapped once onto a cover.

        ``res`` overrides ``room_resolution`` (texels per side) for this draw.
        """
        return self._make(rng, "book", int(res or self.room_resolution))
