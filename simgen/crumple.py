"""Crumpling actions: drops, in-air pushes, force-capped PD grasps, hang-drops and folds.

Every action moves the towel through forces only (``xfrc_applied`` on vertex bodies), never
by teleporting vertices, so contacts and plasticity stay physical. Grasps are PD "hands"
on small vertex patches with a force cap of a few towel weights: raw impulses launch a
light towel off the table, a capped pinch cannot.

Modes (``crumple.mode_weights``), chosen to resemble the real dataset's configurations:
- ``flat``: laid flat on the table (tests, and the "all corners visible" configuration);
- ``drop``: dropped from ``drop_height_m`` with random tilt and random in-air forces on
  edge and corner patches;
- ``hang_drop``: held by one edge/corner patch at the drop height, swung, released;
- ``crumple``: ``drop`` followed by 1-4 grasp actions (drag, lift, push) on patches;
- ``fold``: dropped nearly flat, then folded once or twice by two hands along the
  towel's own axes (fold line at a random fraction of its length);
- ``targeted``: laid down nearly flat, then arranged by a recipe of manipulation
  primitives aimed at a ViCoS configuration class (simgen.recipes, simgen.primitives).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from simgen.cloth import ClothHandle
from simgen.config import CrumpleConfig

CRUMPLE_MODES = ("flat", "drop", "hang_drop", "crumple", "fold", "targeted")


def _smoothstep(x: float) -> float:
    x = float(np.clip(x, 0.0, 1.0))
    return x * x * (3.0 - 2.0 * x)


@dataclass
class Push:
    """A constant force on a patch for a short time (in-air randomisation)."""

    vertices: np.ndarray
    start: float
    duration: float
    force: np.ndarray

    def as_meta(self) -> dict:
        return dict(kind="air_force", vertex=int(self.vertices[len(self.vertices) // 2]), start_s=self.start,
                    duration_s=self.duration, force_n=self.force.tolist())


@dataclass
class Grasp:
    """One or two PD hands moving patches along an arc: up by ``lift``, across by ``moves``."""

    kind: str
    patches: list[np.ndarray]
    start: float
    duration: float
    moves: list[np.ndarray]                    # horizontal displacement per hand (3,)
    lift: float
    stiffness_scale: float = 1.0
    hold_only: bool = False                    # hang: keep the patch where it is, with a swing
    swing: np.ndarray = field(default_factory=lambda: np.zeros(3))
    swing_hz: float = 0.0
    origin: list[np.ndarray] | None = None     # patch positions when the grasp starts
    profile: str = "arc"                       # arc: up, across, down | lift_release: up, across, let go high
    hold: float = 0.0                          # seconds the hand stays at its final target before letting go
    force_scale: float = 1.0                   # multiplies the force cap (crumple.grasp_force_cap_weights)

    @property
    def end(self) -> float:
        return self.start + self.duration + self.hold

    def targets(self, t: float, hand: int) -> np.ndarray:
        s = np.clip((t - self.start) / self.duration, 0.0, 1.0)
        base = self.origin[hand]
        if self.hold_only:
            return base + self.swing[None] * np.sin(2 * np.pi * self.swing_hz * (t - self.start))
        if self.profile == "lift_release":  # up (first 60 %) and across, released at the top
            offset = self.moves[hand] * _smoothstep(s) + np.array([0.0, 0.0, self.lift * _smoothstep(s / 0.6)])
            return base + offset
        # up (first 30 %), across (20-80 %), down (last 30 %): lifting before moving makes the
        # hand raise a flap instead of dragging the whole towel over the table
        up = _smoothstep(s / 0.3) - _smoothstep((s - 0.7) / 0.3)
        # a move is (3,) for the whole patch or (P, 3) per vertex (a flap turned over, simgen.primitives)
        offset = self.moves[hand] * _smoothstep((s - 0.2) / 0.6) + np.array([0.0, 0.0, self.lift * up])
        return base + offset

    def as_meta(self) -> dict:
        return dict(kind=self.kind, vertices=[int(p[len(p) // 2]) for p in self.patches], start_s=self.start,
                    duration_s=self.duration, lift_m=self.lift,
                    moves_m=[np.asarray(m).reshape(-1, 3).mean(0).tolist() for m in self.moves])


def initial_pose(rng: np.random.Generator, cloth: ClothHandle, mode: str, cfg: CrumpleConfig,
                 yaw_range_deg: tuple[float, float]) -> tuple[np.ndarray, dict]:
    """Vertex positions (N, 3) of the flat towel before the drop, and the draw for the metadata."""
    rest = cloth.rest - cloth.rest.mean(0)
    yaw = np.radians(rng.uniform(*yaw_range_deg))
    if mode == "flat":
        tilt = np.zeros(2)
        height = cloth.params.radius_m
    elif mode == "laid":  # spread out by hand: nearly flat, a few centimetres up
        tilt = np.radians(rng.uniform(-cfg.lay_tilt_max_deg, cfg.lay_tilt_max_deg, 2))
        height = float(rng.uniform(*cfg.lay_height_range_m)) + 0.5 * float(max(cloth.params.size_m)) * \
            float(np.abs(np.sin(tilt)).max())
    else:
        scale = 0.15 if mode == "fold" else 1.0
        tilt = np.radians(rng.uniform(-cfg.tilt_max_deg, cfg.tilt_max_deg, 2) * scale)
        height = cfg.drop_height_m
    jitter = rng.uniform(-cfg.drop_xy_jitter_m, cfg.drop_xy_jitter_m, 2)
    rot = _rot_z(yaw) @ _rot_y(tilt[1]) @ _rot_x(tilt[0])
    pos = rest @ rot.T + np.array([jitter[0], jitter[1], height])
    return pos, dict(yaw_deg=float(np.degrees(yaw)), tilt_deg=np.degrees(tilt).tolist(), height_m=float(height),
                     xy_m=jitter.tolist())


def _rot_x(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _rot_y(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rot_z(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def air_pushes(rng: np.random.Generator, cloth: ClothHandle, cfg: CrumpleConfig, weight_n: float) -> list[Push]:
    boundary = cloth.boundary_vertices()
    out = []
    for _ in range(rng.integers(cfg.air_force_count_range[0], cfg.air_force_count_range[1] + 1)):
        v = boundary[rng.integers(len(boundary))]
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        out.append(Push(cloth.patch(v), rng.uniform(0.0, 0.25), rng.uniform(0.05, 0.1),
                        rng.uniform(*cfg.air_force_weight_range) * weight_n * direction))
    return out


def hang_grasp(rng: np.random.Generator, cloth: ClothHandle, cfg: CrumpleConfig) -> Grasp:
    boundary = cloth.boundary_vertices()
    v = boundary[rng.integers(len(boundary))]
    swing = np.r_[rng.uniform(-0.15, 0.15, 2), 0.0]
    return Grasp("hang", [cloth.patch(v)], 0.0, rng.uniform(*cfg.hang_time_range_s), [np.zeros(3)], 0.0,
                 stiffness_scale=6.0, hold_only=True, swing=swing, swing_hz=rng.uniform(0.5, 1.5))


def ground_actions(rng: np.random.Generator, cloth: ClothHandle, positions: np.ndarray, mode: str,
                   cfg: CrumpleConfig, start: float) -> list[Grasp]:
    """Grasp actions planned from where the towel landed (positions (N, 3))."""
    actions: list[Grasp] = []
    t = start
    if mode == "crumple":
        n = rng.integers(cfg.action_count_range[0], cfg.action_count_range[1] + 1)
        for _ in range(n):
            kind = cfg.action_kinds[rng.integers(len(cfg.action_kinds))]
            actions.append(_single_grasp(rng, cloth, positions, kind, t))
            t = actions[-1].end + rng.uniform(0.05, 0.2)
    elif mode == "fold":
        actions.append(fold_action(rng, cloth, positions, int(rng.integers(2)), t, cfg.fold_fraction_range))
    return actions


def _single_grasp(rng, cloth: ClothHandle, positions: np.ndarray, kind: str, start: float) -> Grasp:
    corners = [c for c, _, _ in cloth.corner_vertices()]
    if kind == "tuck":
        return _tuck(rng, cloth, positions, start)
    boundary = cloth.boundary_vertices()
    v = corners[rng.integers(4)] if rng.random() < 0.5 else boundary[rng.integers(len(boundary))]
    size = float(min(cloth.params.size_m))
    to_centre = positions.mean(0)[:2] - positions[v, :2]
    heading = np.arctan2(to_centre[1], to_centre[0]) + rng.normal(0, 0.6)
    if kind == "push":
        lift, dist = rng.uniform(0.0, 0.01), rng.uniform(0.2, 0.6) * size
    elif kind == "drag":
        lift, dist = rng.uniform(0.01, 0.04), rng.uniform(0.2, 0.8) * size
    else:  # lift: up and over, lands folded-over or bunched
        lift, dist = rng.uniform(0.05, 0.15), rng.uniform(0.3, 0.9) * size
    move = dist * np.array([np.cos(heading), np.sin(heading), 0.0])
    return Grasp(kind, [cloth.patch(v)], start, rng.uniform(0.4, 0.7), [move], lift)


def _tuck(rng, cloth: ClothHandle, positions: np.ndarray, start: float) -> Grasp:
    """Tuck a corner under: lift the cloth a few grid steps in from a corner until the corner
    dangles, move the grip inwards over where the corner hangs, and lower it on top."""
    nx, ny = cloth.grid
    ci = int(rng.integers(4))
    cx, cy = ((0, 0), (nx - 1, 0), (nx - 1, ny - 1), (0, ny - 1))[ci]
    k = int(rng.integers(2, max(3, min(nx, ny) // 3 + 1)))
    dx, dy = (1 if cx == 0 else -1), (1 if cy == 0 else -1)
    style = rng.integers(3)
    ix, iy = (cx + dx * k, cy + dy * k) if style == 0 else ((cx + dx * k, cy) if style == 1 else (cx, cy + dy * k))
    grip = cloth.vertex(ix, iy)
    inward = positions[grip] - positions[cloth.vertex(cx, cy)]
    inward[2] = 0.0
    reach = float(np.linalg.norm(inward))
    move = inward / max(reach, 1e-9) * reach * rng.uniform(0.4, 0.9)
    lift = 1.2 * reach + 0.03
    return Grasp("tuck", [cloth.patch(grip)], start, rng.uniform(0.6, 0.8), [move], lift)


def fold_action(rng: np.random.Generator, cloth: ClothHandle, positions: np.ndarray, axis: int,
                start: float, fraction_range: tuple[float, float] = (0.35, 0.75),
                toward: np.ndarray | None = None) -> Grasp:
    """Two hands take the far edge of one side of the towel's ``axis`` and lay it over the fold line.

    Planned from the current positions (N, 3), so a second fold acts on the folded towel.
    With ``toward`` (a point (2,), e.g. the table centre) the flap is carried towards it, so
    a towel lying near the table edge is not folded over the edge.
    """
    reverse = bool(rng.integers(2))
    nx, ny = cloth.grid
    grid = positions.reshape(nx, ny, 3)
    direction = (grid[-1, :, :2].mean(0) - grid[0, :, :2].mean(0)) if axis == 0 else \
        (grid[:, -1, :2].mean(0) - grid[:, 0, :2].mean(0))
    direction /= max(np.linalg.norm(direction), 1e-9)
    if toward is not None:  # the flip side is the one at negative s: it moves along +direction
        reverse = bool((np.asarray(toward) - positions[:, :2].mean(0)) @ direction < 0)
    if reverse:
        direction = -direction
    centre = positions[:, :2].mean(0)
    s = (positions[:, :2] - centre) @ direction
    perp = np.array([-direction[1], direction[0]])
    r = (positions[:, :2] - centre) @ perp
    # the flipped side is the one at negative s; grasp its two extreme points along the edge
    band = np.where(s < s.min() + 0.6 * cloth.params.spacing_m[axis] + 0.01)[0]
    hands = [band[np.argmin(r[band])], band[np.argmax(r[band])]]
    length = s.max() - s.min()
    fold_at = s.min() + rng.uniform(*fraction_range) * length
    moves = []
    for v in hands:
        d = 2.0 * (fold_at - s[v])
        moves.append(np.r_[d * direction, 0.0])
    # a flat arc: high enough to lift the flap off, low enough not to hoist the whole towel
    lift = min(0.35 * float(np.max([np.linalg.norm(m) for m in moves])) + 0.02, 0.15)
    return Grasp(f"fold_{'xy'[axis]}", [cloth.patch(v) for v in hands], start, rng.uniform(0.6, 0.8),
                 moves, lift)
