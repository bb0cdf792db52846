"""The room around the towel: a finite table with legs, a floor, walls, furniture and hard negatives.

Why: on a table that fills the whole picture a detector never sees a table corner, a chair,
a shelf or a sheet of paper, and then fires on them in real photos. So the table here is
an object (a top with a visible thickness and edges, four legs, sometimes an apron)
standing on a textured floor in a closed room (four walls and a ceiling, so a camera up to
1.6 m away never looks into a void), with chairs, shelves, a parked robot arm, side desks
with a monitor and a keyboard, boxes, cables, boards and doors, all drawn per sample.

Cost: everything here is static and visual only (``contype = conaffinity = 0``), so it
adds no physics time; only the table top collides, through the scene's plane (infinite
for contact, hidden from the renderer in geom group 3, at the table top). Pieces are a few
boxes and capsules each (a chair is 7) and share few textures.

Table-top objects ("items": books, paper sheets, boxes, trays, tape rolls, keyboards,
monitors, cables) are the hard negatives: corners that are not towel corners. They are
static too, so they are placed after the towel and its clutter have settled, on free table
that no towel vertex comes near, by writing body poses into the model as the camera and
the lights are; until then they wait far below the floor. They get their own instance ids
(``FIRST_ITEM_INSTANCE + j``); the room, the table and the furniture are background (0).

A furniture piece (or a tall item) that would stand in the camera's way to the towel, or
that holds the camera or a light, is moved out of the room for that view
(:meth:`simgen.scene.Scene.set_camera`), as a photographer would frame the towel.

Frames: the world has the table top at z = 0 and the towel's drop point near the origin;
the table is offset instead (``table_centre_xy``) and the floor is at z = -table height.
Each piece is a static body at ``pos`` turned by ``yaw`` about z; its parts are in the
body frame with z = 0 at what it stands on (the floor, or the table top for items).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import mujoco
import numpy as np

from simgen.colour import hsv
from simgen.config import RoomConfig
from simgen.textures import TextureSource

#: Instance id of table-top item j (the towel is 1, clutter 2 + k; 100 leaves room for clutter).
FIRST_ITEM_INSTANCE = 100
#: Where unplaced items and pieces moved out of view wait: below the floor and beyond the far plane.
PARK_Z = -50.0
#: The scene's own table material (simgen.scene adds it); room parts may use it by this name.
TABLE_MATERIAL = "table"
_WALL_THICKNESS = 0.1


# ----------------------------------------------------------------------------- plain data
@dataclass(frozen=True)
class Part:
    """One visual geom of a piece, in the piece's body frame (metres)."""

    shape: str                                   # box | plane | cylinder | capsule | mesh
    size: tuple[float, float, float]             # MuJoCo geom size; for a mesh its bounding half extents
    pos: tuple[float, float, float]
    material: str
    quat: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    mesh: str | None = None
    # the floor, walls and ceiling cast none: nothing they could shade is in view, and in every
    # directional shadow map they would fill all texels (the largest part of a room's render)
    casts_shadow: bool = True

    def extent(self) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned bounding box in the body frame: centre (3,), half extents (3,)."""
        r, h = self.size[0], self.size[1]
        local = {"box": np.asarray(self.size), "plane": np.array([r, h, 0.0]), "cylinder": np.array([r, r, h]),
                 "capsule": np.array([r, r, h + r])}.get(self.shape, np.asarray(self.size))
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, np.asarray(self.quat, dtype=np.float64))
        return np.asarray(self.pos, dtype=np.float64), np.abs(rot.reshape(3, 3)) @ local


@dataclass(frozen=True)
class Material:
    """A room material: a colour, optionally a texture (tiled every ``repeat_m`` metres, or once per face)."""

    rgba: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0)
    texture: str | None = None                   # key of RoomSpec.textures
    repeat_m: float | None = None
    specular: float = 0.2
    shininess: float = 0.3
    emission: float = 0.0


@dataclass(frozen=True)
class Piece:
    """A static body: furniture, an item, or part of the room's structure."""

    kind: str
    name: str                                    # body name in the model
    pos: tuple[float, float, float]
    yaw: float                                   # radians about z
    parts: tuple[Part, ...]
    meta: dict = field(default_factory=dict, compare=False)

    @cached_property
    def _boxes(self) -> tuple[np.ndarray, np.ndarray]:
        ext = [p.extent() for p in self.parts]
        return np.array([c for c, _ in ext]), np.array([h for _, h in ext])

    def boxes(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounding boxes of the parts in the body frame: centres (P, 3), half extents (P, 3).

        Computed once per piece (placement tries and every view's clear-view test reuse them).
        """
        return self._boxes

    def footprint(self) -> tuple[np.ndarray, np.ndarray]:
        """The body-frame xy bounding rectangle: centre (2,), half size (2,)."""
        c, h = self._boxes
        lo, hi = (c - h).min(0)[:2], (c + h).max(0)[:2]
        return (lo + hi) / 2, (hi - lo) / 2

    def height(self) -> float:
        c, h = self.boxes()
        return float((c + h)[:, 2].max())


@dataclass
class RoomSpec:
    """Everything :func:`add_room` builds; drawn by :func:`draw_room` from the room stream."""

    table_half_size_m: tuple[float, float]
    table_centre_xy: tuple[float, float]
    table_height_m: float
    table_thickness_m: float
    structure: list[Piece]                       # floor, walls, ceiling, the table: always there
    furniture: list[Piece]                       # moved out of a view they block
    items: list[Piece]                           # table-top hard negatives, parked until placed
    materials: dict[str, Material]
    textures: dict[str, np.ndarray] = field(repr=False)
    meshes: dict[str, tuple[np.ndarray, np.ndarray]] = field(repr=False)
    meta: dict = field(default_factory=dict)


# ----------------------------------------------------------------------------- small geometry helpers
def yaw_quat(yaw: float) -> tuple[float, float, float, float]:
    return (float(np.cos(yaw / 2)), 0.0, 0.0, float(np.sin(yaw / 2)))


def _rot2(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s], [s, c]])


def _box(size, pos, material: str, quat=(1.0, 0.0, 0.0, 0.0)) -> Part:
    return Part("box", tuple(float(v) for v in size), tuple(float(v) for v in pos), material,
                tuple(float(v) for v in quat))


def _segment(shape: str, a, b, radius: float, material: str) -> Part:
    """A cylinder or capsule from point a to point b (body frame)."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    d = b - a
    length = float(np.linalg.norm(d))
    quat = np.zeros(4)
    mujoco.mju_quatZ2Vec(quat, d / max(length, 1e-9))
    return Part(shape, (float(radius), length / 2, 0.0), tuple(((a + b) / 2).tolist()), material,
                tuple(quat.tolist()))


def _axis_cylinder(centre, axis, radius: float, half_length: float, material: str) -> Part:
    c = np.asarray(centre, dtype=np.float64)
    u = np.asarray(axis, dtype=np.float64) / np.linalg.norm(axis)
    return _segment("cylinder", c - half_length * u, c + half_length * u, radius, material)


def ring_mesh(outer: float, inner: float, half_width: float, sections: int = 28) -> tuple[np.ndarray, np.ndarray]:
    """A closed annulus (tape roll) around z: vertices (V, 3), outward-facing triangles (F, 3).

    Each face group (outer wall, inner wall, top, bottom) has its own vertices, so the
    rim stays a sharp edge in the shading instead of being averaged round.
    """
    a = np.linspace(0.0, 2 * np.pi, sections, endpoint=False)
    ring = np.stack([np.cos(a), np.sin(a)], 1)
    groups = [(outer, -half_width, outer, half_width), (inner, half_width, inner, -half_width),
              (outer, half_width, inner, half_width), (inner, -half_width, outer, -half_width)]
    verts, faces = [], []
    k = np.arange(sections)
    nxt = (k + 1) % sections
    for g, (r0, z0, r1, z1) in enumerate(groups):
        base = 2 * sections * g
        verts.append(np.c_[ring * r0, np.full(sections, z0)])
        verts.append(np.c_[ring * r1, np.full(sections, z1)])
        p0, p1, q0, q1 = base + k, base + nxt, base + sections + k, base + sections + nxt
        faces += [np.stack([p0, p1, q1], 1), np.stack([p0, q1, q0], 1)]
    return np.concatenate(verts).astype(np.float64), np.concatenate(faces).astype(np.int32)


def keys_image(rng: np.random.Generator, key: np.ndarray, gap: np.ndarray) -> np.ndarray:
    """A keyboard's key field, uint8 (64, 192, 3): 5 rows of keys with a space bar (cheap, no text)."""
    yy, xx = np.mgrid[0:64, 0:192].astype(np.float64)
    fy, row = np.modf(yy / 64 * 5)
    fx = np.modf(xx / 192 * 15 + 0.5 * (row % 2) * (row < 4))[0]
    keys = (fx > 0.1) & (fx < 0.9) & (fy > 0.12) & (fy < 0.88)
    space = (row == 4) & (xx > 55) & (xx < 137) & (fy > 0.12) & (fy < 0.88)
    keys = keys & ~((row == 4) & (xx > 50) & (xx < 142)) | space
    img = np.where(keys[..., None], key[None, None] * rng.uniform(0.95, 1.05), gap[None, None])
    return (np.clip(img, 0, 1) * 255 + 0.5).astype(np.uint8)


class FootprintRect:
    """An oriented rectangle on the floor or the table (world xy), for overlap tests."""

    _SIGNS = np.array([[1, 1], [1, -1], [-1, -1], [-1, 1]], dtype=np.float64)

    def __init__(self, centre, half, yaw: float = 0.0) -> None:
        self.centre = np.asarray(centre, dtype=np.float64)
        self.half = np.asarray(half, dtype=np.float64)
        self.rot = _rot2(yaw)
        self._corners = self.centre + (self._SIGNS * self.half) @ self.rot.T

    @classmethod
    def of_piece(cls, piece: Piece, pos_xy, yaw: float, grow: float = 0.0) -> FootprintRect:
        c, h = piece.footprint()
        return cls(np.asarray(pos_xy) + _rot2(yaw) @ c, h + grow, yaw)

    def corners(self) -> np.ndarray:
        return self._corners

    def overlaps(self, other: FootprintRect) -> bool:
        """Separating-axis test of two oriented rectangles."""
        if np.abs(self.centre - other.centre).max() > np.hypot(*self.half) + np.hypot(*other.half):
            return False  # too far apart to touch
        axes = np.r_[self.rot.T, other.rot.T]
        a, b = self._corners @ axes.T, other._corners @ axes.T
        return not ((a.max(0) < b.min(0)) | (b.max(0) < a.min(0))).any()

    def inside(self, lo, hi) -> bool:
        c = self.corners()
        return bool((c >= np.asarray(lo)).all() and (c <= np.asarray(hi)).all())


# ----------------------------------------------------------------------------- drawing
class _Draw:
    """Drawing state of one room: the random stream, materials, textures and meshes so far."""

    def __init__(self, rng: np.random.Generator, cfg: RoomConfig, textures: TextureSource) -> None:
        self.rng = rng
        self.cfg = cfg
        self.source = textures
        self.materials: dict[str, Material] = {}
        self.textures: dict[str, np.ndarray] = {}
        self.meshes: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self.families: dict[str, str] = {}

    def colour(self, name: str, rgb, specular: float = 0.2, shininess: float = 0.3, emission: float = 0.0) -> str:
        key = f"room_{name}_{len(self.materials)}"
        self.materials[key] = Material(rgba=(*(float(v) for v in rgb), 1.0), specular=specular, shininess=shininess,
                                       emission=emission)
        return key

    def textured(self, name: str, texture: str, rgb=(1.0, 1.0, 1.0), repeat_m: float | None = None,
                 specular: float = 0.1, shininess: float = 0.2) -> str:
        key = f"room_{name}_{len(self.materials)}"
        self.materials[key] = Material(rgba=(*(float(v) for v in rgb), 1.0), texture=texture, repeat_m=repeat_m,
                                       specular=specular, shininess=shininess)
        return key

    def role_texture(self, role: str) -> str:
        """The room's one texture of ``role`` (floor, wall, paper, book), drawn on first use and shared.

        ``TextureSource.floor()`` etc. pick the family; the resolution is the room's
        (``scene.room.texture_resolution``, else ``textures.room_resolution``): at 256 texels
        the four roles cost ~16 ms a sample, at 512 ~40 ms, most of the room's time budget.
        """
        if role not in self.textures:
            family, image = getattr(self.source, role)(self.rng, self.cfg.texture_resolution)
            self.textures[role] = image
            self.families[role] = family
        return role

    # a few recurring looks
    def metal(self) -> str:
        v = self.rng.choice([0.08, 0.2, 0.55, 0.75, 0.9])
        return self.colour("metal", hsv(self.rng.uniform(0.5, 0.7), self.rng.uniform(0, 0.1), v), 0.6, 0.6)

    def painted(self, name: str) -> str:
        rng = self.rng
        if rng.random() < 0.5:  # neutral: white, greys, black
            rgb = hsv(0.0, 0.0, rng.choice([0.1, 0.3, 0.6, 0.85, 0.95]))
        else:
            rgb = hsv(rng.random(), rng.uniform(0.2, 0.8), rng.uniform(0.25, 0.9))
        return self.colour(name, rgb, 0.25, 0.3)

    def wood_or_painted(self, name: str) -> str:
        return TABLE_MATERIAL if self.rng.random() < 0.35 else self.painted(name)


def _table(d: _Draw, half: tuple[float, float], height: float, thickness: float) -> tuple[list[Part], dict]:
    """The table under the scene's top plane (z = 0): a top box (its edges), four legs, sometimes an apron."""
    rng = d.rng
    hx, hy = half
    # 1 mm under the plane, which draws the top face itself (finely gridded for the lighting)
    parts = [_box((hx, hy, (thickness - 0.001) / 2), (0, 0, -0.001 - (thickness - 0.001) / 2), TABLE_MATERIAL)]
    style = str(rng.choice(["square", "round", "metal_square", "metal_round"]))
    material = TABLE_MATERIAL if not style.startswith("metal") else d.metal()
    leg = float(rng.uniform(0.018, 0.035))
    inset = float(rng.uniform(0.02, 0.1)) + leg
    apron = bool(rng.random() < 0.5)
    leg_half = (height - thickness) / 2
    for sx in (-1, 1):
        for sy in (-1, 1):
            x, y = sx * (hx - inset), sy * (hy - inset)
            if style.endswith("round"):
                parts.append(Part("cylinder", (leg, leg_half, 0.0), (x, y, -thickness - leg_half), material))
            else:
                parts.append(_box((leg, leg, leg_half), (x, y, -thickness - leg_half), material))
    if apron:
        depth = float(rng.uniform(0.05, 0.1))
        z = -thickness - depth / 2
        parts += [_box((hx - inset, 0.01, depth / 2), (0, sy * (hy - inset), z), material) for sy in (-1, 1)]
        parts += [_box((0.01, hy - inset, depth / 2), (sx * (hx - inset), 0, z), material) for sx in (-1, 1)]
    return parts, dict(legs=style, leg_half_width_m=leg, apron=apron)


def _chair(d: _Draw) -> tuple[list[Part], dict]:
    """A chair facing +x: four legs with the back on the rear two, or an office chair on a star base."""
    rng = d.rng
    w, dep = rng.uniform(0.40, 0.50), rng.uniform(0.40, 0.48)
    seat_z, seat_t, back_h = rng.uniform(0.42, 0.50), rng.uniform(0.025, 0.06), rng.uniform(0.30, 0.45)
    seat = d.painted("chair_seat") if rng.random() < 0.7 else TABLE_MATERIAL
    frame = d.metal() if rng.random() < 0.6 else seat
    parts = [_box((dep / 2, w / 2, seat_t / 2), (0, 0, seat_z - seat_t / 2), seat)]
    if rng.random() < 0.55:
        leg = rng.uniform(0.012, 0.022)
        x, y = dep / 2 - leg - 0.01, w / 2 - leg - 0.01
        low = (seat_z - seat_t) / 2
        parts += [_box((leg, leg, low), (x, sy * y, low), frame) for sy in (-1, 1)]
        top = (seat_z + back_h) / 2  # the rear legs run on up as the back's posts
        parts += [_box((leg, leg, top), (-x, sy * y, top), frame) for sy in (-1, 1)]
        parts.append(_box((0.012, y, back_h * 0.25), (-x, 0, seat_z + back_h * 0.7), seat))
        style = "four_legs"
    else:
        column = seat_z - seat_t - 0.08
        parts.append(Part("cylinder", (0.025, column / 2, 0.0), (0, 0, 0.08 + column / 2), frame))
        for k in range(5):
            a = 2 * np.pi * k / 5 + rng.uniform(-0.1, 0.1)
            tip = np.array([0.3 * np.cos(a), 0.3 * np.sin(a), 0.05])
            parts.append(_segment("capsule", (0, 0, 0.07), tip, 0.018, frame))
        tilt = rng.uniform(0.05, 0.25)
        back = np.array([-dep / 2 - 0.03, 0, seat_z + 0.05 + back_h / 2])
        q = np.zeros(4)
        mujoco.mju_axisAngle2Quat(q, np.array([0.0, 1.0, 0.0]), -tilt)
        parts.append(_box((0.03, w / 2 * 0.95, back_h / 2), back, seat, q))
        parts.append(_box((0.02, 0.03, 0.06), (-dep / 2 - 0.02, 0, seat_z + 0.02), frame))
        style = "office"
    return parts, dict(style=style, seat_height_m=float(seat_z), width_m=float(w))


def _shelf(d: _Draw) -> tuple[list[Part], dict]:
    """A shelf against the wall (back at y = 0, front towards +y) with books and boxes on its boards."""
    rng = d.rng
    w, dep, h = rng.uniform(0.6, 1.2), rng.uniform(0.25, 0.4), rng.uniform(0.8, 2.0)
    t = rng.uniform(0.018, 0.025)
    body = d.wood_or_painted("shelf")
    levels = int(rng.integers(2, max(3, int(h / 0.35)) + 1))
    parts = [_box((t / 2, dep / 2, h / 2), (sx * (w / 2 - t / 2), dep / 2, h / 2), body) for sx in (-1, 1)]
    zs = [t / 2 + i * (h - t) / (levels - 1) for i in range(levels)]
    parts += [_box((w / 2 - t, dep / 2, t / 2), (0, dep / 2, z), body) for z in zs]
    if rng.random() < 0.6:
        parts.append(_box((w / 2, 0.005, h / 2), (0, 0.005, h / 2), body))
    things = 0
    for z0, z1 in zip(zs[:-1], zs[1:]):
        gap = z1 - z0 - t
        x = -w / 2 + t + rng.uniform(0.0, 0.1)
        while things < 8 and x < w / 2 - t - 0.05:
            if rng.random() < 0.25:
                x += rng.uniform(0.05, 0.25)
                continue
            if rng.random() < 0.65:  # a run of upright books
                for _ in range(int(rng.integers(2, 6))):
                    bt, bh = rng.uniform(0.015, 0.05), min(gap * 0.92, rng.uniform(0.15, 0.3))
                    if x + bt > w / 2 - t or things >= 8:
                        break
                    bd = rng.uniform(0.12, dep - 0.02)
                    parts.append(_box((bt / 2, bd / 2, bh / 2), (x + bt / 2, dep - bd / 2 - 0.01, z0 + t / 2 + bh / 2),
                                      d.painted("spine")))
                    x += bt + 0.002
                    things += 1
            else:  # a storage box
                bw, bh = rng.uniform(0.1, 0.3), min(gap * 0.85, rng.uniform(0.08, 0.25))
                bw = min(bw, w / 2 - t - x)
                bd = rng.uniform(0.15, dep - 0.02)
                parts.append(_box((bw / 2, bd / 2, bh / 2), (x + bw / 2, dep - bd / 2 - 0.01, z0 + t / 2 + bh / 2),
                                  d.painted("storage")))
                x += bw + rng.uniform(0.01, 0.05)
                things += 1
    return parts, dict(width_m=float(w), depth_m=float(dep), height_m=float(h), boards=levels, things=things)


def _robot_arm(d: _Draw, pedestal_top: float) -> tuple[list[Part], dict]:
    """A UR-like six-joint arm parked on a pedestal: capsule links between cylinder joint housings."""
    rng = d.rng
    s = rng.uniform(0.6, 1.0)
    link = d.colour("arm_link", rng.choice([hsv(0, 0, 0.8), hsv(0, 0, 0.93), hsv(0.07, 0.9, 0.9),
                                            hsv(0.6, 0.1, 0.6)]), 0.5, 0.6)
    joint = d.colour("arm_joint", rng.choice([hsv(0.58, 0.6, 0.6), hsv(0, 0, 0.15), hsv(0, 0, 0.7)]), 0.4, 0.5)
    a = rng.uniform(0.12, 0.2)
    parts = [_box((a, a, pedestal_top / 2), (0, 0, pedestal_top / 2), d.metal())]
    yaw = rng.uniform(0, 2 * np.pi)
    e, n, z = np.array([np.cos(yaw), np.sin(yaw), 0.0]), np.array([-np.sin(yaw), np.cos(yaw), 0.0]), np.eye(3)[2]
    for _ in range(12):
        t1, t2, t3 = rng.uniform(-0.5, 1.0), rng.uniform(0.8, 2.6), rng.uniform(-1.2, 1.2)
        shoulder = np.array([0, 0, pedestal_top + 0.15 * s])
        elbow = shoulder + 0.425 * s * (np.sin(t1) * e + np.cos(t1) * z)
        fore = np.sin(t1 + t2) * e + np.cos(t1 + t2) * z
        wrist = elbow + 0.39 * s * fore
        tool = np.cos(t3) * fore + np.sin(t3) * np.cross(n, fore)
        tip = wrist + 0.11 * s * n + 0.15 * s * tool
        if min(elbow[2], wrist[2], tip[2]) > pedestal_top + 0.1:
            break
    else:
        t1, t2 = 0.0, np.pi / 2  # upright with the forearm level: always above the pedestal
        elbow = shoulder + 0.425 * s * z
        fore = e
        wrist = elbow + 0.39 * s * fore
        tool = -z
        tip = wrist + 0.11 * s * n + 0.15 * s * tool
    off = 0.13 * s * n
    parts += [Part("cylinder", (0.075 * s, 0.045 * s, 0.0), (0, 0, pedestal_top + 0.045 * s), joint),
              _axis_cylinder(shoulder, n, 0.065 * s, 0.075 * s, joint),
              _segment("capsule", shoulder + off, elbow + off, 0.045 * s, link),
              _axis_cylinder(elbow + 0.5 * off, n, 0.055 * s, 0.13 * s, joint),
              _segment("capsule", elbow, wrist, 0.038 * s, link),
              _axis_cylinder(wrist + 0.03 * s * n, n, 0.042 * s, 0.05 * s, joint),
              _axis_cylinder(wrist + 0.11 * s * n, tool, 0.042 * s, 0.05 * s, joint),
              _axis_cylinder(wrist + 0.11 * s * n + 0.08 * s * tool, tool, 0.035 * s, 0.025 * s, link)]
    palm = wrist + 0.11 * s * n + 0.12 * s * tool
    grip = d.colour("gripper", hsv(0, 0, rng.choice([0.1, 0.2, 0.8])), 0.3, 0.3)
    side = np.cross(tool, n)
    parts.append(_segment("cylinder", palm - 0.02 * s * tool, palm + 0.02 * s * tool, 0.045 * s, grip))
    parts += [_segment("capsule", palm + 0.03 * s * sd * side, palm + 0.03 * s * sd * side + 0.07 * s * tool,
                       0.01 * s, grip) for sd in (-1, 1)]
    return parts, dict(scale=float(s), shoulder_rad=float(t1), elbow_rad=float(t2),
                       base_yaw_deg=float(np.degrees(yaw)), pedestal_height_m=float(pedestal_top))


def _monitor(d: _Draw) -> tuple[list[Part], dict]:
    """A flat screen on a stand, facing +y, standing at z = 0."""
    rng = d.rng
    sw, sh = rng.uniform(0.45, 0.7), rng.uniform(0.28, 0.42)
    lift = rng.uniform(0.08, 0.16)
    body = d.colour("monitor", hsv(0, 0, rng.choice([0.05, 0.12, 0.25, 0.85])), 0.4, 0.5)
    on = bool(rng.random() < 0.5)
    screen = d.colour("screen", hsv(rng.random(), rng.uniform(0, 0.5), rng.uniform(0.3, 0.7)) if on
                      else hsv(0, 0, 0.03), 0.8, 0.9, emission=0.6 if on else 0.0)
    bezel = rng.uniform(0.008, 0.02)
    depth = rng.uniform(0.012, 0.025)
    parts = [_box((rng.uniform(0.09, 0.13), rng.uniform(0.07, 0.1), 0.006), (0, 0, 0.006), body),
             _box((0.025, 0.012, lift / 2 + 0.05), (0, -0.02, lift / 2 + 0.05), body),
             _box((sw / 2, depth, sh / 2), (0, 0.005, lift + sh / 2), body),
             _box((sw / 2 - bezel, 0.001, sh / 2 - bezel), (0, 0.005 + depth + 0.001, lift + sh / 2), screen)]
    return parts, dict(screen_m=[float(sw), float(sh)], on=on)


def _keyboard(d: _Draw) -> tuple[list[Part], dict]:
    """A keyboard lying at z = 0: a base plate and a slightly raised key field with a key texture."""
    rng = d.rng
    kw, kd, kh = rng.uniform(0.28, 0.45), rng.uniform(0.11, 0.16), rng.uniform(0.008, 0.012)
    dark = rng.random() < 0.6
    base_rgb = hsv(0, 0, rng.uniform(0.05, 0.2) if dark else rng.uniform(0.75, 0.92))
    key_rgb = base_rgb * 1.3 + 0.05 if dark else base_rgb * 1.05
    name = f"keys_{len(d.textures)}"
    d.textures[name] = keys_image(rng, np.clip(key_rgb, 0, 1), base_rgb * 0.6)
    parts = [_box((kw / 2, kd / 2, kh / 2), (0, 0, kh / 2), d.colour("keyboard", base_rgb, 0.3, 0.4)),
             _box((kw / 2 - 0.012, kd / 2 - 0.01, 0.003), (0, 0, kh + 0.003), d.textured("keys", name))]
    return parts, dict(size_m=[float(kw), float(kd)], dark=bool(dark))


def _side_desk(d: _Draw) -> tuple[list[Part], dict]:
    """A desk against the wall (back at y = 0) with a monitor, a keyboard and often a second box."""
    rng = d.rng
    length, depth, height = rng.uniform(1.0, 1.6), rng.uniform(0.6, 0.8), rng.uniform(0.71, 0.77)
    t = rng.uniform(0.02, 0.03)
    top = d.wood_or_painted("desk")
    legs = d.metal()
    parts = [_box((length / 2, depth / 2, t / 2), (0, depth / 2, height - t / 2), top)]
    leg = 0.025
    for sx in (-1, 1):
        for y in (leg + 0.03, depth - leg - 0.03):
            parts.append(_box((leg, leg, (height - t) / 2), (sx * (length / 2 - leg - 0.03), y, (height - t) / 2),
                              legs))
    x0 = rng.uniform(-length / 2 + 0.4, length / 2 - 0.4)
    monitor, mmeta = _monitor(d)
    keyboard, _ = _keyboard(d)
    for p in monitor:
        parts.append(Part(p.shape, p.size, (p.pos[0] + x0, p.pos[1] + 0.15, p.pos[2] + height), p.material, p.quat))
    for p in keyboard:
        parts.append(Part(p.shape, p.size, (p.pos[0] + x0, p.pos[1] + depth - 0.2, p.pos[2] + height), p.material,
                          p.quat))
    return parts, dict(length_m=float(length), depth_m=float(depth), height_m=float(height), monitor=mmeta)


def _floor_box(d: _Draw) -> tuple[list[Part], dict]:
    """A cardboard box (with a tape strip) or a plastic crate, standing at z = 0."""
    rng = d.rng
    hx, hy, hz = rng.uniform(0.1, 0.3), rng.uniform(0.1, 0.25), rng.uniform(0.08, 0.25)
    cardboard = rng.random() < 0.7
    rgb = hsv(rng.uniform(0.06, 0.1), rng.uniform(0.35, 0.6), rng.uniform(0.45, 0.8)) if cardboard \
        else hsv(rng.random(), rng.uniform(0.4, 0.9), rng.uniform(0.3, 0.9))
    parts = [_box((hx, hy, hz), (0, 0, hz), d.colour("floor_box", rgb, 0.1, 0.1))]
    if cardboard:
        parts.append(_box((hx + 0.001, 0.025, 0.001), (0, 0, 2 * hz + 0.001),
                          d.colour("tape", hsv(0.08, 0.5, 0.55), 0.6, 0.6)))
    return parts, dict(size_m=[float(2 * hx), float(2 * hy), float(2 * hz)], cardboard=bool(cardboard))


def _cable(d: _Draw, segments: tuple[int, int], step_m: tuple[float, float]) -> tuple[list[Part], dict]:
    """A cable lying at z = 0: a chain of capsules along a random walk starting at the body origin."""
    rng = d.rng
    r = rng.uniform(0.002, 0.006)
    material = d.colour("cable", hsv(0, 0, rng.choice([0.05, 0.15, 0.9])) if rng.random() < 0.7
                        else hsv(rng.random(), 0.7, 0.7), 0.3, 0.4)
    p, heading = np.zeros(3), rng.uniform(0, 2 * np.pi)
    p[2] = r
    parts = []
    for _ in range(int(rng.integers(segments[0], segments[1] + 1))):
        heading += rng.uniform(-0.7, 0.7)
        q = p + rng.uniform(*step_m) * np.array([np.cos(heading), np.sin(heading), 0.0])
        parts.append(_segment("capsule", p, q, r, material))
        p = q
    return parts, dict(radius_m=float(r), segments=len(parts))


def _wall_board(d: _Draw) -> tuple[list[Part], dict]:
    """A whiteboard, pin board or framed poster on the wall (wall at y = 0, facing +y)."""
    rng = d.rng
    bw, bh, z = rng.uniform(0.6, 1.8), rng.uniform(0.4, 1.1), rng.uniform(1.2, 1.7)
    kind = str(rng.choice(["whiteboard", "pin_board", "poster"]))
    surface = {"whiteboard": hsv(0, 0, rng.uniform(0.9, 1.0)), "pin_board": hsv(0.08, 0.5, rng.uniform(0.5, 0.7)),
               "poster": hsv(rng.random(), rng.uniform(0.3, 0.9), rng.uniform(0.3, 0.95))}[kind]
    frame = d.metal() if kind != "pin_board" else TABLE_MATERIAL
    f = rng.uniform(0.01, 0.03)
    parts = [_box((bw / 2, 0.01, bh / 2), (0, 0.01, z), frame),
             _box((bw / 2 - f, 0.002, bh / 2 - f), (0, 0.022, z),
                  d.colour("board", surface, 0.5 if kind == "whiteboard" else 0.05, 0.5))]
    # flat on the wall: their shadows would be a sliver, their shadow-map fill is not
    return [dataclasses.replace(p, casts_shadow=False) for p in parts], dict(style=kind, size_m=[float(bw), float(bh)])


def _door(d: _Draw) -> tuple[list[Part], dict]:
    rng = d.rng
    dw, dh = rng.uniform(0.8, 1.0), rng.uniform(1.95, 2.1)
    panel = d.wood_or_painted("door")
    parts = [_box((dw / 2 + 0.05, 0.012, dh / 2 + 0.025), (0, 0.012, dh / 2 + 0.025), d.painted("door_frame")),
             _box((dw / 2, 0.02, dh / 2), (0, 0.03, dh / 2), panel),
             _box((0.06, 0.03, 0.012), (dw / 2 - 0.1, 0.07, 1.0), d.metal())]
    return [dataclasses.replace(p, casts_shadow=False) for p in parts], dict(size_m=[float(dw), float(dh)])


# ----------------------------------------------------------------------------- table-top items
def _book(d: _Draw) -> tuple[list[Part], dict]:
    """Covers (book texture, tinted) round a cream page block, lying at z = 0, spine at -x."""
    rng = d.rng
    bx, by, bz = rng.uniform(0.13, 0.25), rng.uniform(0.17, 0.30), rng.uniform(0.01, 0.06)
    tex = d.role_texture("book")
    cover = d.textured("book", tex, hsv(rng.random(), rng.uniform(0, 0.35), rng.uniform(0.75, 1.0)), None, 0.2, 0.3)
    c = rng.uniform(0.0015, 0.003)
    pages = d.colour("pages", hsv(0.12, rng.uniform(0.03, 0.15), rng.uniform(0.85, 0.97)), 0.05, 0.1)
    inset = rng.uniform(0.002, 0.005)
    parts = [_box((bx / 2, by / 2, c / 2), (0, 0, c / 2), cover),
             _box((bx / 2, by / 2, c / 2), (0, 0, bz - c / 2), cover),
             _box((bx / 2 - inset, by / 2 - inset, bz / 2 - c), (inset, 0, bz / 2), pages),
             _box((c / 2, by / 2, bz / 2), (-bx / 2 + c / 2, 0, bz / 2), cover)]
    return parts, dict(size_m=[float(bx), float(by), float(bz)])


def _paper(d: _Draw) -> tuple[list[Part], dict]:
    """A 1 mm sheet: A4/letter/A5 with a printed or ruled texture, or a plain note or card."""
    rng = d.rng
    fmt = str(rng.choice(["a4", "a4", "letter", "a5", "note", "card"]))
    sx, sy = {"a4": (0.21, 0.297), "letter": (0.216, 0.279), "a5": (0.148, 0.21), "note": (0.076, 0.076),
              "card": (0.127, 0.076)}[fmt]
    if fmt in ("note", "card") or rng.random() < 0.15:
        rgb = hsv(rng.uniform(0.1, 0.2), rng.uniform(0.4, 0.8), 0.95) if fmt == "note" else hsv(0.1, 0.03, 0.96)
        material = d.colour("paper", rgb, 0.05, 0.1)
    else:
        tex = d.role_texture("paper")
        material = d.textured("paper", tex, (1.0, 1.0, 1.0), None, 0.05, 0.1)
    return [_box((sx / 2, sy / 2, 0.0005), (0, 0, 0.0005), material)], dict(format=fmt, size_m=[sx, sy])


def _item_box(d: _Draw) -> tuple[list[Part], dict]:
    """A product or cardboard box with sharp corners."""
    rng = d.rng
    hx, hy, hz = rng.uniform(0.025, 0.15), rng.uniform(0.025, 0.12), rng.uniform(0.01, 0.075)
    if rng.random() < 0.5:
        name = f"box_{len(d.textures)}"
        d.textures[name] = d.source.clutter(rng)[1]
        material = d.textured("item_box", name, (1.0, 1.0, 1.0), None, 0.3, 0.4)
    else:
        material = d.colour("item_box", hsv(rng.uniform(0.06, 0.1), rng.uniform(0.35, 0.6), rng.uniform(0.45, 0.8)),
                            0.1, 0.1)
    return [_box((hx, hy, hz), (0, 0, hz), material)], dict(size_m=[float(2 * hx), float(2 * hy), float(2 * hz)])


def _tray(d: _Draw) -> tuple[list[Part], dict]:
    """A shallow tray: a base plate and four rims."""
    rng = d.rng
    hx, hy, h, w = rng.uniform(0.12, 0.23), rng.uniform(0.09, 0.17), rng.uniform(0.015, 0.05), rng.uniform(0.003, 0.008)
    material = d.painted("tray") if rng.random() < 0.7 else d.metal()
    parts = [_box((hx, hy, w / 2), (0, 0, w / 2), material)]
    parts += [_box((hx, w / 2, h / 2), (0, s * (hy - w / 2), h / 2), material) for s in (-1, 1)]
    parts += [_box((w / 2, hy - w, h / 2), (s * (hx - w / 2), 0, h / 2), material) for s in (-1, 1)]
    return parts, dict(size_m=[float(2 * hx), float(2 * hy), float(h)])


def _tape(d: _Draw) -> tuple[list[Part], dict]:
    """A tape roll lying flat: a tape ring round a cardboard core (two ring meshes)."""
    rng = d.rng
    outer, core = rng.uniform(0.035, 0.06), rng.uniform(0.028, 0.04)
    core = min(core, outer - 0.006)
    hw = rng.uniform(0.006, 0.025)
    style = str(rng.choice(["packing", "duct", "masking", "electrical", "painter"]))
    rgb = {"packing": hsv(0.08, 0.6, 0.6), "duct": hsv(0, 0, 0.6), "masking": hsv(0.12, 0.25, 0.9),
           "electrical": hsv(0, 0, 0.08), "painter": hsv(0.58, 0.6, 0.85)}[style]
    tape = d.colour("tape", rgb, 0.5, 0.6)
    card = d.colour("core", hsv(0.08, 0.45, 0.65), 0.05, 0.1)
    k = len(d.meshes)
    d.meshes[f"tape_{k}"] = ring_mesh(outer, core, hw)
    d.meshes[f"core_{k + 1}"] = ring_mesh(core, core - 0.004, hw + 0.0005)
    parts = [Part("mesh", (outer, outer, hw), (0, 0, hw + 0.0005), tape, mesh=f"tape_{k}"),
             Part("mesh", (core, core, hw + 0.0005), (0, 0, hw + 0.0005), card, mesh=f"core_{k + 1}")]
    return parts, dict(style=style, outer_radius_m=float(outer), width_m=float(2 * hw))


_ITEM_MAKERS = {
    "book": _book, "paper": _paper, "box": _item_box, "tray": _tray, "tape": _tape, "keyboard": _keyboard,
    "monitor": _monitor, "cable": lambda d: _cable(d, (3, 5), (0.05, 0.12)),
}


# ----------------------------------------------------------------------------- the room
def draw_room(rng: np.random.Generator, cfg: RoomConfig, towel_size_m: tuple[float, float],
              textures: TextureSource) -> RoomSpec:
    """Draw a table, a room around it, its furniture and the table-top items (parked).

    The table's centre is drawn so that the towel's drop point (the origin) lies anywhere
    on it at least a towel half-diagonal plus ``cfg.towel_edge_margin_m`` from every edge;
    a table too small for that towel is enlarged to fit.
    """
    d = _Draw(rng, cfg, textures)
    margin = 0.5 * float(np.hypot(*towel_size_m)) + cfg.towel_edge_margin_m
    size = np.array([rng.uniform(*cfg.table_length_range_m), rng.uniform(*cfg.table_width_range_m)])
    if rng.random() < 0.5:
        size = size[::-1]
    half = np.maximum(size / 2, margin + 0.01)
    centre = -np.array([rng.uniform(-1, 1) * (h - margin) for h in half])
    height = float(rng.uniform(*cfg.table_height_range_m))
    thickness = float(rng.uniform(*cfg.table_top_thickness_range_m))
    floor_z = -height
    lo_t, hi_t = centre - half, centre + half
    # walls: each drawn from the origin, and at least 0.6 m clear of the table for chairs
    lo = np.minimum(-rng.uniform(*cfg.wall_distance_range_m, 2), lo_t - 0.6)
    hi = np.maximum(rng.uniform(*cfg.wall_distance_range_m, 2), hi_t + 0.6)
    ceiling = floor_z + float(rng.uniform(*cfg.ceiling_height_range_m))

    floor_tex = d.role_texture("floor")
    wall_tex = d.role_texture("wall")
    floor = d.textured("floor", floor_tex, (1, 1, 1), float(rng.uniform(*cfg.floor_texture_repeat_range_m)), 0.15, 0.3)
    wall = d.textured("wall", wall_tex, (1, 1, 1), float(rng.uniform(*cfg.wall_texture_repeat_range_m)), 0.05, 0.1)
    ceiling_mat = d.colour("ceiling", hsv(0.1, 0.03, rng.uniform(0.8, 0.95)), 0.0, 0.0)
    skirting = d.colour("skirting", hsv(0, 0, rng.choice([0.15, 0.5, 0.9])), 0.3, 0.3)
    mid, ext = (lo + hi) / 2, (hi - lo) / 2
    tw = _WALL_THICKNESS
    room_h = ceiling - floor_z
    zc = (floor_z + ceiling) / 2
    # the floor is a box: MuJoCo lights per vertex, so a gridded plane would show a spot light's
    # pool on the floor, but even a 50 cm grid costs ~15 ms a render (a box: under 1 ms)
    shell = [_box((ext[0] + tw, ext[1] + tw, 0.05), (mid[0], mid[1], floor_z - 0.05), floor),
             _box((ext[0] + tw, ext[1] + tw, 0.05), (mid[0], mid[1], ceiling + 0.05), ceiling_mat)]
    # walls as boxes whose local z is the wall's normal, so the texture lies on the wall face upright
    for axis, side in ((0, -1), (0, 1), (1, -1), (1, 1)):
        along = ext[1 - axis] + tw
        pos = mid.copy()
        pos[axis] = (lo if side < 0 else hi)[axis] + side * tw / 2
        # columns: where the box's local x (along), y (up) and z (thickness) point in the world
        frame = np.array([[0, 0, 1], [1, 0, 0], [0, 1, 0]] if axis == 0 else [[1, 0, 0], [0, 0, -1], [0, 1, 0]],
                         dtype=np.float64)
        q = np.zeros(4)
        mujoco.mju_mat2Quat(q, frame.flatten())
        shell.append(_box((along, room_h / 2, tw / 2), (pos[0], pos[1], zc), wall, q))
        skirt = np.array([ext[0], ext[1], 0.04])
        skirt[axis] = 0.008
        spos = pos.copy()
        spos[axis] = (lo if side < 0 else hi)[axis] - side * 0.008
        shell.append(_box(skirt, (spos[0], spos[1], floor_z + 0.04), skirting))
    table_parts, table_meta = _table(d, (float(half[0]), float(half[1])), height, thickness)
    shell = [dataclasses.replace(p, casts_shadow=False) for p in shell]
    structure = [Piece("room", "room_shell", (0.0, 0.0, 0.0), 0.0, tuple(shell)),
                 Piece("table", "room_table", (float(centre[0]), float(centre[1]), 0.0), 0.0, tuple(table_parts))]

    occupied = [FootprintRect(centre, half + 0.05)]
    furniture: list[Piece] = []
    fc = cfg.furniture

    def count(r: tuple[int, int]) -> int:
        return int(rng.integers(r[0], r[1] + 1))

    def add(kind: str, parts: list[Part], meta: dict, propose, table_ok: bool = False, tries: int = 20) -> None:
        """Place a piece at the first proposed pose (x, y, yaw) where it is inside the room and free."""
        probe = Piece(kind, "", (0, 0, 0), 0.0, tuple(parts))
        for _ in range(tries):
            x, y, yaw = propose()
            rect = FootprintRect.of_piece(probe, (x, y), yaw)
            if not rect.inside(lo, hi) or any(rect.overlaps(o) for o in occupied[int(table_ok):]):
                continue
            occupied.append(rect)
            furniture.append(Piece(kind, f"room_{kind}_{len(furniture)}", (float(x), float(y), floor_z), float(yaw),
                                   tuple(parts), dict(meta, kind=kind, xy_m=[float(x), float(y)],
                                                      yaw_deg=float(np.degrees(yaw)))))
            return

    def beside_table(depth: float):
        """A pose just outside a random table edge, facing the table (local +x towards it)."""
        def propose():
            axis, side = int(rng.integers(2)), int(rng.choice([-1, 1]))
            along = rng.uniform(-half[1 - axis], half[1 - axis]) * 0.8
            out = np.zeros(2)
            out[axis] = side
            p = centre + out * (half[axis] + 0.06 + rng.uniform(0.0, 0.4) + depth)
            p[1 - axis] += along
            return p[0], p[1], float(np.arctan2(-out[1], -out[0]) + rng.uniform(-0.4, 0.4))
        return propose

    def anywhere(margin_m: float):
        def propose():
            return rng.uniform(lo[0] + margin_m, hi[0] - margin_m), rng.uniform(lo[1] + margin_m, hi[1] - margin_m), \
                rng.uniform(0, 2 * np.pi)
        return propose

    def against_wall():
        """A pose on a random wall's inner face, the piece's local +y pointing into the room."""
        def propose():
            axis, side = int(rng.integers(2)), int(rng.choice([-1, 1]))
            p = np.array([rng.uniform(lo[0] + 0.6, hi[0] - 0.6), rng.uniform(lo[1] + 0.6, hi[1] - 0.6)])
            p[axis] = (lo if side < 0 else hi)[axis] + 1e-3 * -side
            inward = np.zeros(2)
            inward[axis] = -side
            return p[0], p[1], float(np.arctan2(-inward[0], inward[1]))
        return propose

    for _ in range(count(fc.doors)):
        add("door", *_door(d), against_wall())
    for _ in range(count(fc.wall_boards)):
        add("wall_board", *_wall_board(d), against_wall())
    for _ in range(count(fc.shelves)):
        add("shelf", *_shelf(d), against_wall())
    for _ in range(count(fc.side_desks)):
        add("side_desk", *_side_desk(d), against_wall())
    for _ in range(count(fc.robot_arms)):
        parts, meta = _robot_arm(d, float(height + rng.uniform(-0.05, 0.1)))
        # only the pedestal must stay off the table; the links may reach over it, well above the towel
        pedestal = parts[:1]
        probe_meta = dict(meta)
        placed = len(furniture)
        add("robot_arm_pedestal", pedestal, probe_meta, beside_table(0.2))
        if len(furniture) > placed:
            base = furniture.pop()
            arm = Piece("robot_arm", f"room_robot_arm_{len(furniture)}", base.pos, base.yaw,
                        tuple(parts), dict(base.meta, kind="robot_arm"))
            if _arm_clear_of_table(arm, centre, half):
                furniture.append(arm)
            else:
                occupied.pop()
    for _ in range(count(fc.chairs)):
        parts, meta = _chair(d)
        add("chair", parts, meta, beside_table(0.25) if rng.random() < 0.8 else anywhere(0.4))
    for _ in range(count(fc.floor_boxes)):
        add("floor_box", *_floor_box(d), anywhere(0.3))
    for _ in range(count(fc.floor_cables)):
        parts, meta = _cable(d, (4, 8), (0.12, 0.3))
        placed = len(furniture)
        add("floor_cable", parts, meta, anywhere(0.1), table_ok=True)
        if len(furniture) > placed:
            occupied.pop()  # cables lie flat; other pieces may stand on them

    hc = cfg.hard_negatives
    names = sorted(hc.kind_weights)
    weights = np.array([hc.kind_weights[n] for n in names])
    items = []
    for j in range(count(hc.count_range)):
        kind = names[rng.choice(len(names), p=weights / weights.sum())]
        parts, meta = _ITEM_MAKERS[kind](d)
        items.append(Piece(kind, f"item_{j}", (0.0, 0.0, PARK_Z), 0.0, tuple(parts),
                           dict(meta, kind=kind, instance=FIRST_ITEM_INSTANCE + j)))

    meta: dict[str, Any] = dict(
        room=True,
        table=dict(size_m=[float(2 * half[0]), float(2 * half[1])], centre_xy_m=centre.tolist(), height_m=height,
                   thickness_m=thickness, **table_meta),
        walls=dict(x_m=[float(lo[0]), float(hi[0])], y_m=[float(lo[1]), float(hi[1])], ceiling_z_m=float(ceiling)),
        textures=dict(d.families),
        furniture=[p.meta for p in furniture],
        hard_negatives=[p.meta for p in items])
    return RoomSpec(table_half_size_m=(float(half[0]), float(half[1])), table_centre_xy=(float(centre[0]),
                    float(centre[1])), table_height_m=height, table_thickness_m=thickness, structure=structure,
                    furniture=furniture, items=items, materials=d.materials, textures=d.textures, meshes=d.meshes,
                    meta=meta)


def _arm_clear_of_table(arm: Piece, centre: np.ndarray, half: np.ndarray) -> bool:
    """Whether every arm part over the table is at least 0.35 m above its top (clear of towel and clutter)."""
    c, h = world_boxes(arm, np.asarray(arm.pos), arm.yaw)
    over = (np.abs(c[:, :2] - centre) < half + h[:, :2]).all(1)
    return bool((c[over, 2] - h[over, 2] > 0.35).all())


def plain_table_meta(half_size_m: tuple[float, float], thickness_m: float) -> dict:
    """``meta["scene"]`` of the plain table (no room): the same keys, nothing around it."""
    return dict(room=False, table=dict(size_m=[2 * half_size_m[0], 2 * half_size_m[1]], centre_xy_m=[0.0, 0.0],
                                       thickness_m=thickness_m), furniture=[], hard_negatives=[])


# ----------------------------------------------------------------------------- building
def add_room(spec: mujoco.MjSpec, room: RoomSpec) -> None:
    """Add the room's textures, materials, meshes and static bodies to ``spec`` (visual only)."""
    for name, image in room.textures.items():
        h, w = image.shape[:2]
        tex = spec.add_texture(name=f"room_tex_{name}", type=mujoco.mjtTexture.mjTEXTURE_2D, width=w, height=h,
                               nchannel=3)
        tex.data = np.ascontiguousarray(image, dtype=np.uint8).tobytes()
    for name, m in room.materials.items():
        kwargs: dict[str, Any] = dict(rgba=list(m.rgba), specular=m.specular, shininess=m.shininess,
                                      emission=m.emission)
        if m.repeat_m:
            kwargs.update(texrepeat=[1.0 / m.repeat_m, 1.0 / m.repeat_m], texuniform=True)
        mat = spec.add_material(name=name, **kwargs)
        if m.texture is not None:
            mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = f"room_tex_{m.texture}"
    for name, (verts, faces) in room.meshes.items():
        mesh = spec.add_mesh(name=f"room_mesh_{name}")
        mesh.uservert = verts.flatten().tolist()
        mesh.userface = faces.flatten().tolist()
    types = {"box": mujoco.mjtGeom.mjGEOM_BOX, "plane": mujoco.mjtGeom.mjGEOM_PLANE,
             "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
             "capsule": mujoco.mjtGeom.mjGEOM_CAPSULE, "mesh": mujoco.mjtGeom.mjGEOM_MESH}
    for piece in room.structure + room.furniture + room.items:
        body = spec.worldbody.add_body(name=piece.name, pos=list(piece.pos), quat=list(yaw_quat(piece.yaw)))
        for p in piece.parts:
            kwargs = dict(type=types[p.shape], pos=list(p.pos), quat=list(p.quat), material=p.material, contype=0,
                          conaffinity=0, castshadow=p.casts_shadow)
            if p.shape == "mesh":
                kwargs["meshname"] = f"room_mesh_{p.mesh}"
            else:
                kwargs["size"] = list(p.size)
            body.add_geom(**kwargs)


# ----------------------------------------------------------------------------- after settling
def footprint_distance(points: np.ndarray, piece: Piece, xy: np.ndarray, yaw: float) -> np.ndarray:
    """Distance (N,) from world points (N, 2) to the xy footprint of ``piece`` posed at (xy, yaw).

    Each part is a rounded rectangle: boxes exactly, capsules as their segment plus radius,
    upright cylinders and rings as discs.
    """
    rot = _rot2(yaw)
    local = (points - xy) @ rot  # into the piece frame
    best = np.full(len(points), np.inf)
    for p, c, h in zip(piece.parts, *piece.boxes()):
        if p.shape == "capsule":  # lying segment: distance to the segment minus the radius
            rmat = np.zeros(9)
            mujoco.mju_quat2Mat(rmat, np.asarray(p.quat))
            axis = rmat.reshape(3, 3)[:2, 2]
            a, b = c[:2] - axis * p.size[1], c[:2] + axis * p.size[1]
            ab = b - a
            t = np.clip(((local - a) @ ab) / max(ab @ ab, 1e-12), 0, 1)
            dist = np.linalg.norm(local - (a + t[:, None] * ab), axis=1) - p.size[0]
        elif p.shape in ("cylinder", "mesh") and abs(p.quat[0]) > 0.999:
            dist = np.linalg.norm(local - c[:2], axis=1) - p.size[0]
        else:
            dist = np.linalg.norm(np.maximum(np.abs(local - c[:2]) - h[:2], 0.0), axis=1)
        best = np.minimum(best, dist)
    return best


def segments_hit_boxes(start: np.ndarray, end: np.ndarray, centres: np.ndarray, halves: np.ndarray) -> np.ndarray:
    """Whether each segment (S, 3) -> (S, 3) passes through each axis-aligned box (P, 3): bool (S, P)."""
    d = (end - start)[:, None, :]
    d = np.where(np.abs(d) < 1e-12, 1e-12, d)
    t1 = (centres[None] - halves[None] - start[:, None]) / d
    t2 = (centres[None] + halves[None] - start[:, None]) / d
    near = np.minimum(t1, t2).max(-1)
    far = np.maximum(t1, t2).min(-1)
    return (far >= np.maximum(near, 0.0)) & (near <= 1.0)


def world_boxes(piece: Piece, pos: np.ndarray, yaw: float) -> tuple[np.ndarray, np.ndarray]:
    """World axis-aligned boxes of the parts of ``piece`` posed at (pos, yaw): centres, halves (P, 3)."""
    c, h = piece.boxes()
    rot = np.eye(3)
    rot[:2, :2] = _rot2(yaw)
    return pos + c @ rot.T, h @ np.abs(rot).T


__all__ = ["FIRST_ITEM_INSTANCE", "FootprintRect", "Material", "PARK_Z", "Part", "Piece", "RoomSpec", "add_room",
           "draw_room", "footprint_distance", "keys_image", "plain_table_meta", "ring_mesh", "segments_hit_boxes",
           "world_boxes"]
