"""Household-object meshes made with trimesh: mug, bottle, can and carton.

Each builder returns a :class:`MeshData` in metres, centred at the origin with its base
at z = -height / 2, plus cylindrical texture coordinates so a random label texture wraps
round the object. MuJoCo collides with the convex hull of a mesh; a mug's hull includes
its handle, which is a fair stand-in for contact with a towel.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np
import trimesh

MESH_KINDS = ("mug", "bottle", "can", "carton")


@dataclass(frozen=True)
class MeshData:
    vertices: np.ndarray   # (V, 3) float32, metres
    faces: np.ndarray      # (F, 3) int32
    texcoords: np.ndarray  # (V, 2) float32 in [0, 1]
    half_height: float     # metres, for placing the object on a surface
    radius: float          # horizontal bounding radius in metres


def _revolve(profile: list[tuple[float, float]], sections: int = 24) -> trimesh.Trimesh:
    """Surface of revolution of (radius, z) points around the z axis."""
    return trimesh.creation.revolve(np.asarray(profile, dtype=np.float64), sections=sections)


def _finish(mesh: trimesh.Trimesh) -> MeshData:
    v = np.asarray(mesh.vertices, dtype=np.float64)
    lo, hi = v.min(0), v.max(0)
    centre = np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2])
    v = v - centre
    u = np.arctan2(v[:, 1], v[:, 0]) / (2 * np.pi) + 0.5
    h = (v[:, 2] - v[:, 2].min()) / max(np.ptp(v[:, 2]), 1e-9)
    return MeshData(vertices=v.astype(np.float32), faces=np.asarray(mesh.faces, dtype=np.int32),
                    texcoords=np.stack([u, h], 1).astype(np.float32), half_height=float(np.ptp(v[:, 2]) / 2),
                    radius=float(np.linalg.norm(v[:, :2], axis=1).max()))


@cache
def make_mesh(kind: str) -> MeshData:
    """Nominal-size mesh of ``kind`` (one of MESH_KINDS); scaled per sample by the scene."""
    if kind == "mug":
        r, h, wall = 0.04, 0.095, 0.004
        cup = _revolve([(0.0, 0.0), (r, 0.0), (r, h), (r - wall, h), (r - wall, wall), (0.0, wall)])
        handle = trimesh.creation.torus(major_radius=0.028, minor_radius=0.006, major_sections=16,
                                        minor_sections=8)
        handle.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))
        handle.apply_translation([r + 0.012, 0.0, h / 2])
        return _finish(trimesh.util.concatenate([cup, handle]))
    if kind == "bottle":
        r, h = 0.033, 0.22
        return _finish(_revolve([(0.0, 0.0), (r, 0.0), (r, 0.6 * h), (0.4 * r, 0.8 * h), (0.4 * r, h), (0.0, h)]))
    if kind == "can":
        r, h = 0.033, 0.115
        return _finish(_revolve([(0.0, 0.0), (0.85 * r, 0.0), (r, 0.008), (r, h - 0.01), (0.85 * r, h),
                                 (0.0, h)]))
    if kind == "carton":
        return _finish(trimesh.creation.box(extents=(0.07, 0.07, 0.16)))
    raise ValueError(f"unknown mesh kind {kind!r}; expected one of {MESH_KINDS}")
