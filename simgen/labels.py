"""Corner labels: pixel position, visibility with its reason, and the approach angle.

Visibility rule (all three must hold for a corner to be labelled visible):
1. In frame: the projected corner lies inside the image and in front of the camera.
2. Ray test: a ray from the camera centre towards the corner vertex meets nothing closer
   than the corner minus ``ray_tolerance``: the towel's mid-surface triangles via
   mujoco.mj_rayFlex (faces only, so the corner's own surface is hit exactly at the
   corner), table and clutter (and the ellipsoid elements) via mujoco.mj_ray. The
   tolerance (cloth radius, 3 mm) is below the 2-radius gap of two stacked layers, so a
   corner under a single fold layer is caught.
3. Depth test: within ``pixel_radius`` pixels of the projected corner at least one
   rendered depth is not in front of the corner by more than ``depth_tolerance``. The
   renderer draws the cloth surface inflated by its radius (3 mm towards the camera), so
   the tolerance (5 mm) lies between the corner's own surface (-3 mm) and a layer lying
   on top of it (-9 mm); the window matters because a corner sits on the outline.
A hidden corner's reason is ``out_of_frame``, else whatever blocks it: the towel itself
(``self_occluded``) or a clutter object (``occluded_by_clutter``), taken from the first
ray hit, or from the instance mask at the corner when only the depth test failed.

Stacked corners (``hide_stacked``): a corner is a point, so two corners on nearly one
camera ray both pass the tests above (a fold's lower corner a few centimetres under the
upper one, the corners of a towel bunched into a ball). In the image they are one grasp
point, and no detector can put two peaks a few pixels apart: the corner nearest the
camera keeps the label, and the others are hidden as ``stacked``.

Angle: the outward bisector, in the image, of the two towel edges that meet at the corner
(their first grid segments, projected). When the projected edges are nearly collinear
or folded onto each other (the corner seen edge-on), the projection of the 3D outward
bisector is used instead; ``angle_source`` in the metadata says which. The (x2, y2) point
and theta come from dataset_contract.angles, the one place the ViCoS convention lives.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import mujoco
import numpy as np

from dataset_contract.angles import approach_angle, approach_point
from simgen.camera import CameraPose, Intrinsics, project
from simgen.scene import FIRST_CLUTTER_INSTANCE, TOWEL_INSTANCE, Scene

HIDDEN_REASONS = (None, "self_occluded", "occluded_by_clutter", "out_of_frame", "stacked")
_MIN_OPENING_DEG = 15.0
_MAX_OPENING_DEG = 170.0


@dataclass(frozen=True)
class CornerLabel:
    index: int                    # 0..3, grid corners (0,0), (nx-1,0), (nx-1,ny-1), (0,ny-1)
    vertex: int
    position_m: np.ndarray        # (3,) world
    pixel: np.ndarray             # (2,) (u, v)
    depth_m: float                # along the optical axis
    in_frame: bool
    visible: bool
    hidden_reason: str | None
    theta: float                  # radians, ViCoS convention (dataset_contract.angles)
    angle_source: str             # image_bisector | projected_3d_bisector
    opening_deg: float
    ray_hit: str                  # none | towel | clutter | table
    support: str | None = None    # on_table | on_cloth | covered, from the 3-D state (simgen.configuration)

    def point_row(self) -> np.ndarray:
        """(x1, y1, x2, y2) for the annotation file."""
        return np.r_[self.pixel, approach_point(self.pixel, self.theta)]

    def as_meta(self) -> dict:
        return dict(index=self.index, vertex=self.vertex, position_m=self.position_m.tolist(),
                    pixel=self.pixel.tolist(), depth_m=self.depth_m, in_frame=self.in_frame, visible=self.visible,
                    hidden_reason=self.hidden_reason, angle_rad=self.theta, angle_deg=float(np.degrees(self.theta)),
                    angle_source=self.angle_source, opening_deg=self.opening_deg, ray_hit=self.ray_hit,
                    support=self.support)


def corner_angle(corner_px: np.ndarray, edge_a_px: np.ndarray, edge_b_px: np.ndarray,
                 bisector_3d_px: np.ndarray | None = None) -> tuple[float, str, float]:
    """ViCoS theta (radians) of a corner from its two edge neighbours, all as pixels (2,).

    Returns (theta, source, opening angle in degrees between the projected edges).
    """
    a, b = edge_a_px - corner_px, edge_b_px - corner_px
    na, nb = np.linalg.norm(a), np.linalg.norm(b)
    opening = 0.0
    if na > 1e-6 and nb > 1e-6:
        a, b = a / na, b / nb
        opening = float(np.degrees(np.arccos(np.clip(a @ b, -1.0, 1.0))))
        outward = -(a + b)
        if _MIN_OPENING_DEG <= opening <= _MAX_OPENING_DEG and np.linalg.norm(outward) > 1e-3:
            outer = corner_px + outward / np.linalg.norm(outward)
            return float(approach_angle(np.r_[corner_px, outer])), "image_bisector", opening
    if bisector_3d_px is None:
        return float("nan"), "degenerate", opening
    return float(approach_angle(np.r_[corner_px, bisector_3d_px])), "projected_3d_bisector", opening


def label_corners(scene: Scene, intr: Intrinsics, pose: CameraPose, depth_m: np.ndarray,
                  instance: np.ndarray, depth_tolerance_m: float, pixel_radius: int,
                  ray_tolerance_m: float | None = None) -> list[CornerLabel]:
    """Labels for the towel's 4 corners from the clean (noise-free) render.

    ``ray_tolerance_m`` defaults to the cloth's collision radius (flexcomp) or its element
    half-thickness plus 1 mm (ellipsoid grid, whose elements the ray can hit).
    """
    if ray_tolerance_m is None:
        p = scene.spec.towel
        ray_tolerance_m = p.radius_m if p.model == "flexcomp" else p.element_thickness_m + 0.001
    _m, d = scene.model, scene.data
    pos = scene.cloth.positions(d)
    labels = []
    for index, (c, ea, eb) in enumerate(scene.cloth.corner_vertices()):
        corner = pos[c]
        e1, e2 = pos[ea] - corner, pos[eb] - corner
        out3 = -(e1 / max(np.linalg.norm(e1), 1e-9) + e2 / max(np.linalg.norm(e2), 1e-9))
        out3 /= max(np.linalg.norm(out3), 1e-9)
        uv, z = project(np.stack([corner, pos[ea], pos[eb], corner + 0.01 * out3]), intr, pose)
        pixel = uv[0]
        in_frame = bool(z[0] > 0 and -0.5 <= pixel[0] < intr.width - 0.5 and -0.5 <= pixel[1] < intr.height - 0.5)
        theta, source, opening = corner_angle(uv[0], uv[1], uv[2], uv[3])
        ray_hit, reason = "none", None
        visible = False
        if not in_frame:
            reason = "out_of_frame"
        else:
            ray_hit = _ray_blocker(scene, pose.t, corner, ray_tolerance_m, int(c))
            depth_ok = _depth_clear(depth_m, pixel, z[0], depth_tolerance_m, pixel_radius)
            visible = ray_hit == "none" and depth_ok
            if not visible:
                blocker = ray_hit
                if blocker == "none":
                    inst = int(instance[int(round(pixel[1])), int(round(pixel[0]))])
                    blocker = "clutter" if inst >= FIRST_CLUTTER_INSTANCE else "towel" if inst == TOWEL_INSTANCE \
                        else "table"
                reason = "occluded_by_clutter" if blocker == "clutter" else "self_occluded"
        labels.append(CornerLabel(index=index, vertex=int(c), position_m=corner.copy(), pixel=pixel.copy(),
                                  depth_m=float(z[0]), in_frame=in_frame, visible=visible, hidden_reason=reason,
                                  theta=theta, angle_source=source, opening_deg=opening, ray_hit=ray_hit))
    return labels


def _ray_blocker(scene: Scene, origin: np.ndarray, target: np.ndarray, tol: float, corner_vertex: int = -1) -> str:
    """What a camera->corner ray hits first before reaching the corner: none | towel | clutter | table."""
    m, d = scene.model, scene.data
    vec = target - origin
    dist = float(np.linalg.norm(vec))
    vec = vec / dist
    hits = []
    if scene.cloth.flex_id >= 0:
        vert = np.zeros(1, np.int32)
        h = mujoco.mj_rayFlex(m, d, 0, False, False, True, False, scene.cloth.flex_id, origin, vec, vert)
        if 0 <= h < dist - tol:
            hits.append((h, "towel"))
    # geoms: table, clutter and (ellipsoid grid) cloth elements. The corner's own element and its
    # grid neighbours overlap the corner by design, so rays that hit them are continued past them.
    ignore = set(int(b) for b in scene.cloth.bodies[scene.cloth.patch(corner_vertex)]) if corner_vertex >= 0 \
        else set()
    start, travelled = origin.copy(), 0.0
    for _ in range(8):
        geom = np.full(1, -1, np.int32)
        h = mujoco.mj_ray(m, d, start, vec, None, True, -1, geom)
        if h < 0 or geom[0] < 0 or travelled + h >= dist - tol:
            break
        if int(m.geom_bodyid[geom[0]]) in ignore or geom[0] == scene.table_geom:
            travelled += h + 1e-4
            start = origin + travelled * vec
            continue
        inst = int(scene.geom_instance[geom[0]])
        hits.append((travelled + h, "clutter" if inst >= FIRST_CLUTTER_INSTANCE else
                     "towel" if inst == TOWEL_INSTANCE else "table"))
        break
    if not hits:
        return "none"
    return min(hits)[1]


def _depth_clear(depth: np.ndarray, pixel: np.ndarray, z: float, tol: float, radius: int) -> bool:
    h, w = depth.shape
    u, v = int(round(pixel[0])), int(round(pixel[1]))
    win = depth[max(0, v - radius):min(h, v + radius + 1), max(0, u - radius):min(w, u + radius + 1)]
    win = np.where(win > 0, win, np.inf)  # no surface behind = clear
    return bool((win >= z - tol).any())


def with_supports(labels: list[CornerLabel], supports: tuple[str, ...]) -> list[CornerLabel]:
    """Attach each corner's 3-D support; a corner under another layer of towel is hidden.

    The ray and depth tests can see the tip of a corner that peeks out a few millimetres
    from under a fold; a gripper cannot take it, and ViCoS counts it hidden, so the 3-D
    rule (simgen.configuration) overrides the view here.
    """
    out = []
    for label, support in zip(labels, supports):
        if support == "covered" and label.visible:
            label = dataclasses.replace(label, visible=False, hidden_reason="self_occluded")
        out.append(dataclasses.replace(label, support=support))
    return out


def hide_stacked(labels: list[CornerLabel], min_separation_px: float) -> list[CornerLabel]:
    """Hide every visible corner closer than ``min_separation_px`` to a visible corner nearer
    the camera (see the module doc); the nearest of a stack stays visible."""
    kept: list[np.ndarray] = []
    hidden: set[int] = set()
    for label in sorted((lb for lb in labels if lb.visible), key=lambda lb: lb.depth_m):
        if any(np.linalg.norm(label.pixel - pixel) < min_separation_px for pixel in kept):
            hidden.add(label.index)
        else:
            kept.append(label.pixel)
    return [dataclasses.replace(lb, visible=False, hidden_reason="stacked") if lb.index in hidden else lb
            for lb in labels]


def visible_points(labels: list[CornerLabel]) -> np.ndarray:
    """Annotation rows (N, 4) for the visible corners with a defined angle."""
    rows = [lb.point_row() for lb in labels if lb.visible and np.isfinite(lb.theta)]
    return np.array(rows, dtype=np.float64).reshape(-1, 4)
