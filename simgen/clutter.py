"""Drawing clutter objects and placing them on the table and on the settled towel."""

from __future__ import annotations

import numpy as np

from simgen.config import ClutterConfig
from simgen.meshes import MESH_KINDS
from simgen.scene import ClutterObject, Scene
from simgen.textures import TextureSource


def draw_clutter(rng: np.random.Generator, cfg: ClutterConfig, textures: TextureSource) -> list[ClutterObject]:
    """The objects of one scene (possibly none); sizes in metres, nominal household scale."""
    if rng.random() >= cfg.probability:
        return []
    out = []
    for _ in range(rng.integers(cfg.count_range[0], cfg.count_range[1] + 1)):
        kind = cfg.kinds[rng.integers(len(cfg.kinds))]
        s = rng.uniform(*cfg.scale_range)
        u = rng.uniform
        size = {
            "box": (u(0.02, 0.05) * s, u(0.02, 0.05) * s, u(0.015, 0.04) * s),
            "sphere": (u(0.02, 0.035) * s,),
            "cylinder": (u(0.02, 0.04) * s, u(0.02, 0.06) * s),
            "capsule": (u(0.015, 0.03) * s, u(0.015, 0.04) * s),
            "ellipsoid": (u(0.025, 0.05) * s, u(0.02, 0.04) * s, u(0.015, 0.03) * s),
        }.get(kind, (s,))
        if kind in MESH_KINDS:
            size = (s,)
        _, tex = textures.clutter(rng)
        out.append(ClutterObject(kind=kind, size=tuple(float(v) for v in size), mass_kg=float(u(*cfg.mass_range_kg)),
                                 friction=float(u(*cfg.friction_range)),
                                 on_towel=bool(rng.random() < cfg.on_towel_fraction), texture=tex))
    return out


def place_clutter(rng: np.random.Generator, scene: Scene, on_corner_fraction: float = 0.0) -> list[dict]:
    """Drop each object just above its spot: on a random towel vertex (near a corner for
    ``on_corner_fraction`` of them, so clutter hides corners as in the real dataset), or on
    free table next to the towel. Objects with no free spot stay parked (and are reported)."""
    pos = scene.cloth.positions(scene.data)
    centre = pos[:, :2].mean(0)
    half = np.asarray(scene.spec.table_half_size_m) - 0.08
    table_centre = np.asarray(scene.spec.table_centre_xy)  # the table may be offset from the towel's drop point
    placed: list[tuple[np.ndarray, float]] = []
    report = []
    corners = [c for c, _, _ in scene.cloth.corner_vertices()]
    for k, obj in enumerate(scene.spec.clutter):
        r = obj.footprint_radius()
        spot = None
        near_corner = obj.on_towel and rng.random() < on_corner_fraction
        for _ in range(30):
            if near_corner:
                xy = pos[corners[rng.integers(4)], :2] + rng.uniform(-0.6, 0.6, 2) * r
            elif obj.on_towel:
                xy = pos[rng.integers(len(pos)), :2] + rng.uniform(-0.01, 0.01, 2)
            else:
                ang, dist = rng.uniform(0, 2 * np.pi), rng.uniform(0.12, 0.32)
                xy = centre + dist * np.array([np.cos(ang), np.sin(ang)])
                if np.min(np.linalg.norm(pos[:, :2] - xy, axis=1)) < r + 0.015:
                    continue
            if (np.abs(xy - table_centre) > half).any() or \
                    any(np.linalg.norm(xy - q) < r + rq + 0.01 for q, rq in placed):
                continue
            spot = xy
            break
        if spot is None:
            report.append(dict(obj.as_meta(), placed=False))
            continue
        near = np.linalg.norm(pos[:, :2] - spot, axis=1) < r + 0.01
        ground = float(pos[near, 2].max()) + scene.spec.towel.radius_m if near.any() else 0.0
        z = ground + obj.half_height() + 0.005
        yaw = rng.uniform(0, 2 * np.pi)
        quat = np.array([np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)])
        scene.place_clutter(k, np.array([spot[0], spot[1], z]), quat)
        placed.append((spot, r))
        report.append(dict(obj.as_meta(), placed=True, xy_m=spot.tolist(), on_towel_actual=bool(near.any()),
                           near_corner=bool(near_corner)))
    return report
