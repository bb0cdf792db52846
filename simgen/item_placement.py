"""Hard negatives onto free table, once the towel and its clutter have settled.

Why a module of its own: placing reads the built scene (towel vertices, clutter poses) and
writes body poses into it, so it sits above both the room's geometry (simgen.room) and the
scene (simgen.scene), which itself builds the room's bodies.
"""

from __future__ import annotations

import numpy as np

from simgen.config import HardNegativesConfig
from simgen.room import FootprintRect, footprint_distance
from simgen.scene import Scene


def place_items(rng: np.random.Generator, scene: Scene, cfg: HardNegativesConfig) -> list[dict]:
    """Put each table-top item on free table: clear of every towel vertex by ``towel_clearance_m``,
    of placed clutter and of the other items, and wholly on the table. Most go next to the
    towel (so they are in view); an item with no free spot stays parked and is reported.

    Static, so nothing is simulated: only body poses are written into the model.
    """
    room = scene.spec.room
    if room is None:
        return []
    towel = scene.cloth.positions(scene.data)[:, :2]
    centroid = towel.mean(0)
    centre, half = np.asarray(room.table_centre_xy), np.asarray(room.table_half_size_m)
    clutter_xy = scene.clutter_positions()[:, :2]
    active = scene.model.body_gravcomp[scene.clutter_bodies] == 0 if len(scene.clutter_bodies) else []
    clutter = [(clutter_xy[k], scene.spec.clutter[k].footprint_radius()) for k in range(len(clutter_xy)) if active[k]]
    placed: list[FootprintRect] = []
    report = []
    for j, item in enumerate(room.items):
        fc, fh = item.footprint()
        radius = float(np.hypot(*fh) + np.hypot(*fc))
        spot = None
        for _ in range(cfg.max_tries):
            if rng.random() < 0.5:  # any angle, or square to the table edges as things are often put down
                yaw = rng.uniform(0, 2 * np.pi)
            else:
                yaw = rng.integers(4) * np.pi / 2 + rng.uniform(-0.15, 0.15)
            if rng.random() < cfg.near_towel_fraction:
                phi = rng.uniform(0, 2 * np.pi)
                u = np.array([np.cos(phi), np.sin(phi)])
                reach = float(((towel - centroid) @ u).max())
                xy = centroid + u * (reach + cfg.towel_clearance_m + rng.uniform(0.3, 1.0) * radius +
                                     rng.uniform(0.0, 0.2))
            else:
                xy = centre + rng.uniform(-1, 1, 2) * half
            rect = FootprintRect.of_piece(item, xy, yaw)
            if not rect.inside(centre - half + 0.005, centre + half - 0.005):
                continue
            if footprint_distance(towel, item, xy, yaw).min() < cfg.towel_clearance_m:
                continue
            if any(footprint_distance(q[None], item, xy, yaw)[0] < rq + 0.01 for q, rq in clutter):
                continue
            grown = FootprintRect.of_piece(item, xy, yaw, 0.005)
            if any(grown.overlaps(o) for o in placed):
                continue
            spot = (xy, float(yaw))
            placed.append(rect)
            break
        if spot is None:
            report.append(dict(item.meta, placed=False))
            continue
        scene.place_item(j, spot[0], spot[1])
        report.append(dict(item.meta, placed=True, xy_m=spot[0].tolist(), yaw_deg=float(np.degrees(spot[1]))))
    return report
