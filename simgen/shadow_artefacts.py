"""Statistics of shadow-map artefacts: acne, jagged or displaced shadow edges, holes.

MuJoCo draws shadows from a depth map per light (nearest-texel lookups, no filtering),
and its artefacts are easy to miss by eye in a few images but common over a dataset:
dotted "acne" and stray shadow fields on surfaces that are fully lit, staircase edges,
and holes inside shadows. The statistics here measure them against a scene whose true
shadow is known in closed form: a flat occluder (a towel held flat above the table) lit by
one light, whose shadow on the table (z = 0) is the occluder's outline projected along
the light. They compare two renders of the same view, with and without the light's
shadow, so texture and shading cancel and only the shadow term is left.

Used by tests/simgen/test_render.py to keep the render settings (shadow map size,
``map/shadowclip``, ``map/shadowscale``) free of these artefacts.
"""

from __future__ import annotations

import cv2
import numpy as np

from simgen.camera import CameraPose, Intrinsics, project
from simgen.scene import LightParams

#: A pixel darker than this fraction of its unshadowed value counts as shadowed.
SHADOWED_BELOW = 0.9


def shadow_ratio(shadowed_rgb: np.ndarray, unshadowed_rgb: np.ndarray) -> np.ndarray:
    """Per-pixel brightness with the light's shadow over brightness without it, (H, W) float.

    1 where the shadow changes nothing, about ambient / (ambient + light) inside a shadow.
    Both inputs uint8 (H, W, 3) of the same view.
    """
    lit = shadowed_rgb.astype(np.float64).sum(-1) + 3.0
    free = unshadowed_rgb.astype(np.float64).sum(-1) + 3.0
    return lit / free


def shadow_polygon(occluder_points: np.ndarray, light: LightParams, light_position: np.ndarray,
                   intr: Intrinsics, pose: CameraPose) -> np.ndarray:
    """Pixels (K, 2) of the convex outline of the shadow that points (N, 3) cast on the table z = 0.

    Directional lights project along their direction; spot lights from their position.
    """
    points = np.asarray(occluder_points, dtype=np.float64)
    direction = np.asarray(light.direction, dtype=np.float64)
    if light.kind == "directional":
        ground = points - points[:, 2:3] / direction[2] * direction
    else:
        source = np.asarray(light_position, dtype=np.float64)
        ground = source + (points - source) * (source[2] / (source[2] - points[:, 2]))[:, None]
    uv, _ = project(ground, intr, pose)
    return cv2.convexHull(uv.astype(np.float32))[:, 0, :]


def acne_statistics(ratio: np.ndarray, polygon_px: np.ndarray, receiver: np.ndarray,
                    margin_px: int = 3) -> dict[str, float]:
    """Artefact statistics on the receiving surface, given the true shadow outline in pixels.

    ratio: (H, W) from :func:`shadow_ratio`; receiver: bool (H, W), the pixels of the
    surface the shadow falls on (the table, without the occluder itself); margin_px: band
    around the true outline left out of the acne and hole counts (edge placement and
    anti-aliasing live there; the edge statistic measures it).

    Returns:
        acne_fraction: shadowed pixels among the receiver pixels that are truly lit
            (farther than ``margin_px`` outside the outline): dotted acne and stray fields.
        hole_fraction: lit pixels among the receiver pixels truly in shadow (farther than
            ``margin_px`` inside the outline).
        edge_error_px: pixels where shadowed-or-not disagrees with the true shadow, per
            pixel of outline length: the mean distance (px) between the rendered and the true
            shadow edge, which grows with staircase edges and a misplaced shadow.
    """
    truth = np.zeros(ratio.shape, np.uint8)
    cv2.fillPoly(truth, [np.round(polygon_px).astype(np.int32)], 1)
    kernel = np.ones((2 * margin_px + 1, 2 * margin_px + 1), np.uint8)
    lit = receiver & ~cv2.dilate(truth, kernel).astype(bool)
    dark = receiver & cv2.erode(truth, kernel).astype(bool)
    shadowed = ratio < SHADOWED_BELOW
    disagree = receiver & (shadowed ^ truth.astype(bool))
    length = cv2.arcLength(np.asarray(polygon_px, np.float32), True)
    return dict(acne_fraction=float(shadowed[lit].mean()) if lit.any() else 0.0,
                hole_fraction=float((~shadowed[dark]).mean()) if dark.any() else 0.0,
                edge_error_px=float(disagree.sum() / max(length, 1.0)))
