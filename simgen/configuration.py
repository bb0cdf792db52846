"""What each towel corner lies on, and the sample's ViCoS configuration class, from the 3-D state.

The label is a property of the towel, not of one view: ViCoS photographed each
configuration with and without clutter and from one camera, so simgen decides it from
the settled cloth geometry alone. Each corner is

- ``covered`` when another part of the towel lies above it (it is hidden under the
  towel from any camera that looks down on the table),
- ``on_cloth`` when it is not covered and part of the towel lies under it,
- ``on_table`` otherwise (nothing of the towel under it).

"Above" and "under" are read from the towel's own surface: the grid triangles whose
top-view projection contains the corner, excluding the triangles next to the corner
(a wrinkle beside a corner is not a second layer). A layer counts when it is more than
``layer_gap_m`` away vertically: two stacked layers of cloth with a 3 mm collision radius
sit 6 mm apart, wrinkles within one layer are shallower than that over one grid cell.

``crumpled`` separates the two "1 on table, 1 on cloth" classes of ViCoS. It is measured
as the towel's top-view footprint over its flat area: a towel that is only folded over at
a corner or two keeps most of its footprint, one that was bunched up does not.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dataset_contract.configurations import classify_configuration

SUPPORTS = ("on_table", "on_cloth", "covered")
#: Footprint below this fraction of the flat area counts as "more crumpled".
CRUMPLED_FOOTPRINT = 0.6
_FOOTPRINT_RES = 96


@dataclass(frozen=True)
class ConfigurationState:
    """Per-corner supports (in corner order) and the class they imply."""

    supports: tuple[str, ...]
    folds: int
    footprint: float                      # top-view area / flat area
    height_p95_m: float                   # 95th percentile of the vertex heights
    name: str

    @property
    def on_table(self) -> int:
        return self.supports.count("on_table")

    @property
    def on_cloth(self) -> int:
        return self.supports.count("on_cloth")

    @property
    def covered(self) -> int:
        return self.supports.count("covered")

    @property
    def crumpled(self) -> bool:
        return self.footprint < CRUMPLED_FOOTPRINT

    def as_meta(self) -> dict:
        return {"class": self.name, "on_table": self.on_table, "on_cloth": self.on_cloth, "covered": self.covered,
                "folds": self.folds, "crumpled": self.crumpled, "footprint": self.footprint,
                "height_p95_m": self.height_p95_m, "supports": list(self.supports)}


def grid_triangles(grid: tuple[int, int]) -> np.ndarray:
    """Vertex ids (T, 3) of the two triangles of every grid cell, ids ix * ny + iy."""
    nx, ny = grid
    ix, iy = np.meshgrid(np.arange(nx - 1), np.arange(ny - 1), indexing="ij")
    a = (ix * ny + iy).ravel()
    b, c, d = a + ny, a + ny + 1, a + 1
    return np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])


def _layers_at(point: np.ndarray, positions: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Heights (K,) of the towel surface at the top-view location of ``point`` (3,)."""
    p = positions[triangles]                                  # (T, 3, 3)
    a, b, c = p[:, 0, :2], p[:, 1, :2], p[:, 2, :2]
    v0, v1, v2 = b - a, c - a, point[:2] - a
    den = v0[:, 0] * v1[:, 1] - v1[:, 0] * v0[:, 1]
    ok = np.abs(den) > 1e-12
    den = np.where(ok, den, 1.0)
    s = (v2[:, 0] * v1[:, 1] - v1[:, 0] * v2[:, 1]) / den
    t = (v0[:, 0] * v2[:, 1] - v2[:, 0] * v0[:, 1]) / den
    inside = ok & (s >= 0) & (t >= 0) & (s + t <= 1)
    z = p[:, 0, 2] + s * (p[:, 1, 2] - p[:, 0, 2]) + t * (p[:, 2, 2] - p[:, 0, 2])
    return z[inside]


def _ring(point: np.ndarray, radius: float, positions: np.ndarray, triangles: np.ndarray) -> list[np.ndarray]:
    """Surface heights at 8 points on a horizontal circle of ``radius`` around ``point``."""
    return [_layers_at(point + np.r_[radius * np.cos(a), radius * np.sin(a), 0.0], positions, triangles)
            for a in np.linspace(0.0, 2 * np.pi, 8, endpoint=False)]


def corner_supports(positions: np.ndarray, grid: tuple[int, int], corners: list[int],
                    layer_gap_m: float = 0.004, neighbourhood: int = 1, rest_radius_m: float = 0.02,
                    cover_radius_m: float = 0.012) -> list[str]:
    """Support of each corner vertex: ``on_table``, ``on_cloth`` or ``covered`` (see module doc).

    ``positions`` (N, 3) in metres, grid order ix * ny + iy; ``corners`` vertex ids.
    Triangles within ``neighbourhood`` grid steps of a corner are not layers for it. A
    corner is covered when a higher layer lies over it or within ``cover_radius_m`` of it:
    under a neat fold the lower corner sits right at the upper layer's edge, and a corner
    whose tip peeks out from under another layer by a few millimetres cannot be grasped.
    It lies on cloth when a lower layer is within ``rest_radius_m``: a corner laid onto the
    towel's edge, or onto another corner, rests on the cloth even if its tip reaches past.
    """
    nx, ny = grid
    triangles = grid_triangles(grid)
    tri_ix, tri_iy = triangles // ny, triangles % ny
    out = []
    for c in corners:
        cx, cy = divmod(int(c), ny)
        near = ((np.abs(tri_ix - cx) <= neighbourhood) & (np.abs(tri_iy - cy) <= neighbourhood)).any(1)
        others = triangles[~near]
        heights = _layers_at(positions[c], positions, others)
        zc = positions[c, 2]
        above = [heights, *_ring(positions[c], cover_radius_m, positions, others)]
        below = [heights, *_ring(positions[c], rest_radius_m, positions, others)]
        if any((h > zc + layer_gap_m).any() for h in above):
            out.append("covered")
        elif any((h < zc - layer_gap_m).any() for h in below):
            out.append("on_cloth")
        else:
            out.append("on_table")
    return out


def footprint_fraction(positions: np.ndarray, grid: tuple[int, int], flat_area_m2: float) -> float:
    """Top-view area the towel covers (rasterised), as a fraction of its flat area."""
    import cv2

    xy = positions[:, :2]
    lo, hi = xy.min(0), xy.max(0)
    span = float(max(hi - lo)) + 1e-9
    scale = (_FOOTPRINT_RES - 1) / span
    canvas = np.zeros((_FOOTPRINT_RES, _FOOTPRINT_RES), np.uint8)
    pts = np.rint((xy - lo) * scale).astype(np.int32)
    for tri in grid_triangles(grid):
        cv2.fillConvexPoly(canvas, pts[tri], 1)
    return float(canvas.sum() / (scale * scale) / flat_area_m2)


def classify_state(positions: np.ndarray, grid: tuple[int, int], corners: list[int], size_m: tuple[float, float],
                   folds: int, layer_gap_m: float = 0.004) -> ConfigurationState:
    """The configuration of a settled towel: supports of ``corners`` and the ViCoS class."""
    supports = corner_supports(positions, grid, corners, layer_gap_m)
    footprint = footprint_fraction(positions, grid, size_m[0] * size_m[1])
    p95 = float(np.percentile(positions[:, 2], 95))
    on_table, on_cloth = supports.count("on_table"), supports.count("on_cloth")
    name = classify_configuration(on_table, on_cloth, folds, footprint < CRUMPLED_FOOTPRINT)
    return ConfigurationState(supports=tuple(supports), folds=int(folds), footprint=footprint, height_p95_m=p95,
                              name=name)
