"""A hanging loop or a sewn-in label at one towel corner: small visual-only geometry.

Real towels often have a tape loop or a care label sewn into the hem at one corner; a
detector should learn that such a tab is part of the towel and that the corner is still
the cloth's corner. The tag is attached to the corner vertex body of the cloth (flexcomp
or ellipsoid grid), so it moves with the corner; it has no contact (contype = conaffinity
= 0) and no mass, so the physics is unchanged. Vertex bodies only slide (no rotation), so
the tag keeps its rest orientation, lying in the towel's rest plane along the corner's
outward diagonal (loop) or along one edge (label); it is small enough (<= 5 cm) that this
reads as a tab, also on a crumpled towel.

Instance mask and labels: the tag's geom belongs to a towel body, so
:class:`simgen.scene.Scene` gives it the towel instance id 1, and the corner label's ray
test ignores the corner's own patch bodies, so the tag never hides its own corner (a tag
of another corner may, like any towel part).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from simgen.cloth import REST_HEIGHT_M, TOWEL_NAME, TowelParams
from simgen.colour import hsv

TAG_KINDS = ("loop", "label")


@dataclass(frozen=True)
class TowelTag:
    """One tag: its kind, the corner (0..3, ClothHandle.corner_vertices order) and its size in metres."""

    kind: str
    corner: int
    length_m: float
    width_m: float
    rgba: tuple[float, float, float, float]

    def as_meta(self) -> dict:
        return dict(kind=self.kind, corner=self.corner, length_m=self.length_m, width_m=self.width_m,
                    rgba=list(self.rgba))


def draw_towel_tag(rng: np.random.Generator, probability: float) -> TowelTag | None:
    """A tag on ``probability`` of the towels: loops 4-6 cm long, labels 1.5-3 cm, mostly white."""
    if rng.random() >= probability:
        return None
    kind = TAG_KINDS[int(rng.integers(len(TAG_KINDS)))]
    corner = int(rng.integers(4))
    if kind == "loop":
        length, width = rng.uniform(0.035, 0.055), rng.uniform(0.008, 0.014)
    else:
        length, width = rng.uniform(0.015, 0.03), rng.uniform(0.01, 0.02)
    colour = hsv(rng.random(), rng.uniform(0.0, 0.1), rng.uniform(0.85, 1.0)) if rng.random() < 0.6 else \
        hsv(rng.random(), rng.uniform(0.3, 0.9), rng.uniform(0.3, 0.9))
    return TowelTag(kind=kind, corner=corner, length_m=float(length), width_m=float(width),
                    rgba=(*(float(c) for c in colour), 1.0))


def corner_grid(params: TowelParams, corner: int) -> tuple[int, int]:
    """Grid (ix, iy) of corner 0..3: (0,0), (nx-1,0), (nx-1,ny-1), (0,ny-1), as ClothHandle.corner_vertices."""
    nx, ny = params.grid
    return ((0, 0), (nx - 1, 0), (nx - 1, ny - 1), (0, ny - 1))[corner]


def _corner_body(spec: mujoco.MjSpec, params: TowelParams, corner: int) -> mujoco.MjsBody:
    """The spec body of a corner vertex: by name (ellipsoid grid) or by rest position (flexcomp bodies)."""
    ix, iy = corner_grid(params, corner)
    if params.model != "flexcomp":
        return spec.body(f"{TOWEL_NAME}_{ix}_{iy}")
    sx, sy = params.spacing_m
    want = np.array([-params.size_m[0] / 2 + ix * sx, -params.size_m[1] / 2 + iy * sy])
    best, best_d = None, np.inf
    for body in spec.bodies:
        if not body.name.startswith(f"{TOWEL_NAME}_"):
            continue
        d = float(np.linalg.norm(np.asarray(body.pos)[:2] - want))
        if d < best_d:
            best, best_d = body, d
    if best is None or best_d > 0.25 * min(sx, sy):
        raise RuntimeError(f"towel tag: no flexcomp vertex body at corner {corner} (nearest {best_d:.3f} m)")
    if abs(float(np.asarray(best.pos)[2]) - REST_HEIGHT_M) > 0.01:
        raise RuntimeError("towel tag: the corner body is not at the towel's rest height")
    return best


def add_towel_tag(spec: mujoco.MjSpec, tag: TowelTag, params: TowelParams) -> None:
    """Add the tag's geoms (no contact, no mass) to the corner vertex body of the towel in ``spec``."""
    body = _corner_body(spec, params, tag.corner)
    ix, iy = corner_grid(params, tag.corner)
    out = np.array([-1.0 if ix == 0 else 1.0, -1.0 if iy == 0 else 1.0])
    common = dict(contype=0, conaffinity=0, density=0.0, mass=0.0, group=0, rgba=list(tag.rgba))
    if tag.kind == "loop":
        # a flattened tape loop: two sides from the corner out along the diagonal and a rounded tip
        u = out / np.linalg.norm(out)
        v = np.array([-u[1], u[0]])
        r = 0.0012
        tip = tag.length_m * u
        pts = [(0.004 * u + s * 0.25 * tag.width_m * v, tip + s * 0.5 * tag.width_m * v) for s in (-1, 1)]
        for k, (a, b) in enumerate(pts):
            body.add_geom(name=f"towel_tag_{tag.corner}_side_{k}", type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[r, 0, 0],
                          fromto=[a[0], a[1], 0.0, b[0], b[1], 0.0], **common)
        a, b = pts[0][1], pts[1][1]
        body.add_geom(name=f"towel_tag_{tag.corner}_tip", type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[r, 0, 0],
                      fromto=[a[0], a[1], 0.0, b[0], b[1], 0.0], **common)
    else:
        # a care label sewn into the hem along the corner's x edge, half of it sticking out past the edge;
        # just thicker than the rendered cloth shell (radius) so it shows on both faces
        inward = -out[0]
        centre = np.array([inward * (0.004 + tag.length_m / 2), out[1] * 0.25 * tag.width_m, 0.0])
        half_t = params.radius_m + 0.0006
        body.add_geom(name=f"towel_tag_{tag.corner}_label", type=mujoco.mjtGeom.mjGEOM_BOX,
                      size=[tag.length_m / 2, tag.width_m / 2, half_t], pos=centre.tolist(), **common)
