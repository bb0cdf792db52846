"""The pinhole camera: intrinsics, look-at poses and projection.

Conventions (used in every sample's metadata):
- Pixels: (u, v) = (x right, y down), pixel centres at integer coordinates, so the image
  centre of a W x H image is ((W - 1) / 2, (H - 1) / 2).
- Camera frame: OpenCV, x right, y down, z forward along the optical axis. ``R`` is the
  camera-to-world rotation (its columns are the camera axes in world coordinates) and
  ``t`` the camera centre in world coordinates, so X_world = R @ X_cam + t.
- World frame: z up, the table top at z = 0, metres.
MuJoCo's own camera frame (x right, y up, looking along -z) is converted here only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from simgen.config import CameraConfig, ConfigError

#: Short image side of a drawn camera when ``camera.short_side`` is null (pixels).
DEFAULT_SHORT_SIDE = 512

#: OpenCV camera axes expressed in MuJoCo camera axes (y and z flip).
_CV_FROM_MJ = np.diag([1.0, -1.0, -1.0])


@dataclass(frozen=True)
class Intrinsics:
    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @classmethod
    def create(cls, width: int, height: int, fx: float, fy: float, cx: float | None, cy: float | None) -> Intrinsics:
        """Validate against what MuJoCo's renderer can draw: square pixels, centred principal point."""
        cx = (width - 1) / 2.0 if cx is None else float(cx)
        cy = (height - 1) / 2.0 if cy is None else float(cy)
        if abs(fx - fy) > 1e-6 * fx:
            raise ConfigError(f"camera.fx ({fx}) and camera.fy ({fy}) must be equal: MuJoCo renders square pixels")
        if abs(cx - (width - 1) / 2.0) > 1e-6 or abs(cy - (height - 1) / 2.0) > 1e-6:
            raise ConfigError(f"camera.cx/cy must be the image centre ((W-1)/2, (H-1)/2) = "
                              f"({(width - 1) / 2}, {(height - 1) / 2}); got ({cx}, {cy})")
        return cls(int(width), int(height), float(fx), float(fy), cx, cy)

    @property
    def fovy_deg(self) -> float:
        """Vertical field of view that makes MuJoCo's frustum match fy."""
        return float(np.degrees(2.0 * np.arctan(0.5 * self.height / self.fy)))

    @property
    def fovx_deg(self) -> float:
        """Horizontal field of view, edge to edge of the image (degrees)."""
        return float(np.degrees(2.0 * np.arctan(0.5 * self.width / self.fx)))

    def rescaled(self, short_side: int) -> Intrinsics:
        """The same camera with its short side at ``short_side`` pixels.

        The focal length scales exactly with the short side, so the field of view along the
        short side is unchanged; the long side is rounded to whole pixels (at most half a
        pixel of field of view changes there). The principal point stays centred, which is
        what MuJoCo can render.
        """
        if short_side <= 0:
            raise ConfigError(f"config key 'camera.short_side' must be > 0, got {short_side}")
        scale = short_side / min(self.width, self.height)
        width, height = (int(round(self.width * scale)), int(round(self.height * scale)))
        f = self.fx * scale
        return Intrinsics.create(width, height, f, f, None, None)

    def matrix(self) -> np.ndarray:
        return np.array([[self.fx, 0, self.cx], [0, self.fy, self.cy], [0, 0, 1.0]])

    def as_meta(self) -> dict:
        return dict(fx=self.fx, fy=self.fy, cx=self.cx, cy=self.cy, width=self.width, height=self.height)


@dataclass(frozen=True)
class CameraPose:
    """Camera-to-world rotation R (3, 3) in the OpenCV convention and centre t (3,), metres."""

    R: np.ndarray
    t: np.ndarray

    def mujoco_matrix(self) -> np.ndarray:
        """Camera-to-world rotation in MuJoCo's camera convention (y up, looking along -z)."""
        return self.R @ _CV_FROM_MJ

    def as_meta(self) -> dict:
        return dict(R=self.R.tolist(), t=self.t.tolist(),
                    convention="camera-to-world; camera axes OpenCV (x right, y down, z forward); "
                               "world z up, table top z=0; metres")


def look_at(target: np.ndarray, distance: float, elevation_deg: float, azimuth_deg: float,
            roll_deg: float = 0.0) -> CameraPose:
    """Camera ``distance`` from ``target``, ``elevation`` above the table plane, at ``azimuth``.

    Image 'right' is the horizontal direction perpendicular to the azimuth, which stays
    well defined at 90 degrees elevation (straight down). ``roll`` then turns the camera
    about its optical axis (positive turns the camera's x axis towards its y axis, so the
    scene turns counter-clockwise in the image), as a hand-mounted or tilted robot camera
    does; the target stays on the optical axis, so it still projects to the image centre.
    """
    el, az = np.radians(elevation_deg), np.radians(azimuth_deg)
    target = np.asarray(target, dtype=np.float64)
    offset = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    centre = target + distance * offset
    forward = -offset
    right = np.array([-np.sin(az), np.cos(az), 0.0])
    down = np.cross(forward, right)
    if roll_deg:
        c, s = np.cos(np.radians(roll_deg)), np.sin(np.radians(roll_deg))
        right, down = c * right + s * down, -s * right + c * down
    return CameraPose(R=np.stack([right, down, forward], axis=1), t=centre)


def project(points_world: np.ndarray, intr: Intrinsics, pose: CameraPose) -> tuple[np.ndarray, np.ndarray]:
    """World points (N, 3) -> pixels (N, 2) as (u, v) and depth (N,) in metres along the optical axis."""
    cam = (np.atleast_2d(points_world) - pose.t) @ pose.R
    z = cam[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        u = intr.cx + intr.fx * cam[:, 0] / z
        v = intr.cy + intr.fy * cam[:, 1] / z
    return np.stack([u, v], axis=1), z


def visible_ground_radius(intr: Intrinsics, pose: CameraPose, centre_xy: np.ndarray, max_radius_m: float) -> float:
    """How far from ``centre_xy`` (metres, horizontally) the table plane z = 0 is seen in the image.

    The largest distance of the ground points seen at the four image corners (the footprint
    of a pinhole view on a plane is a quadrilateral, farthest at a corner); a corner ray that
    meets the plane beyond ``max_radius_m``, or never (at or above the horizon), counts as
    ``max_radius_m``.
    """
    u = np.array([-0.5, intr.width - 0.5, intr.width - 0.5, -0.5])
    v = np.array([-0.5, -0.5, intr.height - 0.5, intr.height - 0.5])
    rays = pose.R @ np.stack([(u - intr.cx) / intr.fx, (v - intr.cy) / intr.fy, np.ones(4)])
    radius = 0.0
    for ray in rays.T:
        if ray[2] >= -1e-9:
            return float(max_radius_m)
        point = pose.t + ray * (-pose.t[2] / ray[2])
        radius = max(radius, float(np.hypot(*(point[:2] - np.asarray(centre_xy)[:2]))))
    return min(radius, float(max_radius_m))


def parse_aspect(name: str, key: str = "camera.aspect") -> tuple[int, int]:
    """'16:9' -> (16, 9): width and height of an aspect ratio written ``W:H``."""
    parts = str(name).split(":")
    try:
        w, h = (int(parts[0]), int(parts[1])) if len(parts) == 2 else (0, 0)
    except ValueError:
        w = h = 0
    if w <= 0 or h <= 0:
        raise ConfigError(f"config key '{key}' must be an aspect ratio written W:H (e.g. 16:9), got {name!r}")
    return w, h


def check_camera_config(c: CameraConfig) -> None:
    """Refuse camera settings that cannot be drawn, naming the key (called at sampler construction)."""
    fixed = [c.width, c.height, c.fx]
    if any(v is not None for v in fixed) and any(v is None for v in fixed):
        raise ConfigError("config keys 'camera.width', 'camera.height' and 'camera.fx' go together: set all "
                          "three for a fixed camera, or none to draw the camera per sample")
    if c.width is not None:
        fy = c.fx if c.fy is None else c.fy
        Intrinsics.create(c.width, c.height, c.fx, fy, c.cx, c.cy)
    else:
        if c.aspect is not None:
            parse_aspect(c.aspect)
        for name, weight in c.aspect_weights.items():
            parse_aspect(name, f"camera.aspect_weights.{name}")
            if weight < 0:
                raise ConfigError(f"config key 'camera.aspect_weights.{name}' must be >= 0, got {weight}")
        if c.aspect is None and sum(c.aspect_weights.values()) <= 0:
            raise ConfigError("config key 'camera.aspect_weights' needs at least one positive weight")
        lo, hi = c.hfov_range_deg
        if not 0 < lo <= hi < 180:
            raise ConfigError(f"config key 'camera.hfov_range_deg' must be 0 < low <= high < 180, got {[lo, hi]}")
    if c.short_side is not None and c.short_side <= 0:
        raise ConfigError(f"config key 'camera.short_side' must be > 0, got {c.short_side}")
    lo, hi = c.distance_range_m
    if not 0 < lo <= hi:
        raise ConfigError(f"config key 'camera.distance_range_m' must be 0 < low <= high, got {[lo, hi]}")
    if c.towel_width_fraction_range is not None:
        lo, hi = c.towel_width_fraction_range
        if not 0 < lo <= hi:
            raise ConfigError(f"config key 'camera.towel_width_fraction_range' must be 0 < low <= high, "
                              f"got {[lo, hi]}")


def draw_intrinsics(rng: np.random.Generator, c: CameraConfig) -> tuple[Intrinsics, dict]:
    """The camera of one sample and its draw: a fixed camera (rescaled to ``short_side`` if set),
    or an aspect ratio and a horizontal field of view drawn from the config.

    A fixed camera draws nothing, so its samples use the random stream exactly as before.
    """
    if c.width is not None:
        intr = Intrinsics.create(c.width, c.height, c.fx, c.fx if c.fy is None else c.fy, c.cx, c.cy)
        native = (intr.width, intr.height)
        if c.short_side is not None:
            intr = intr.rescaled(c.short_side)
        return intr, dict(mode="fixed", native_size=list(native), aspect=_aspect_name(intr),
                          hfov_deg=intr.fovx_deg, vfov_deg=intr.fovy_deg)
    if c.aspect is not None:
        aspect = c.aspect
    else:
        names = sorted(c.aspect_weights)
        weights = np.array([c.aspect_weights[n] for n in names], dtype=np.float64)
        aspect = names[int(rng.choice(len(names), p=weights / weights.sum()))]
    aw, ah = parse_aspect(aspect)
    short = DEFAULT_SHORT_SIDE if c.short_side is None else int(c.short_side)
    if aw >= ah:
        width, height = int(round(short * aw / ah)), short
    else:
        width, height = short, int(round(short * ah / aw))
    hfov = float(rng.uniform(*c.hfov_range_deg))
    f = 0.5 * width / np.tan(np.radians(hfov) / 2.0)
    intr = Intrinsics.create(width, height, f, f, None, None)
    return intr, dict(mode="drawn", aspect=aspect, hfov_deg=hfov, vfov_deg=intr.fovy_deg)


def _aspect_name(intr: Intrinsics) -> str:
    """The nearest of the usual aspect names (1:1, 4:3, 16:9 ...) for tags; W:H in lowest terms otherwise."""
    ratio = intr.width / intr.height
    for w, h in ((1, 1), (4, 3), (3, 2), (16, 9), (16, 10), (3, 4), (9, 16)):
        if abs(ratio - w / h) < 0.01:
            return f"{w}:{h}"
    g = np.gcd(intr.width, intr.height)
    return f"{intr.width // g}:{intr.height // g}"


def draw_pose(rng: np.random.Generator, towel_points: np.ndarray, intr: Intrinsics,
              c: CameraConfig) -> tuple[CameraPose, dict]:
    """A random viewpoint looking at the towel (its vertex centroid plus horizontal jitter).

    Draw order: jitter, [distance], elevation, azimuth, roll, [width fraction]. Without a
    ``towel_width_fraction_range`` the distance is uniform in ``distance_range_m`` and drawn
    where the original 0.75-0.85 m camera drew it, so that camera's poses are unchanged.
    With it, the towel's width in the image (its projected extent along the image's u axis,
    as a fraction of the frame width) is what is drawn, log-uniform so small towels in the
    frame are as common as large ones on a log scale, and the distance that gives exactly
    that width under perspective is solved for. The fraction is drawn only from the values
    a distance inside ``distance_range_m`` can give, so no distance piles up at a clipped
    end; when none can (a tiny towel and a far range), the nearer end of the distance range
    that comes closest is used and the draw says ``fraction_clipped``.

    towel_points: (N, 3) towel vertices, world metres.
    """
    points = np.asarray(towel_points, dtype=np.float64)
    target = np.r_[points[:, :2].mean(0), 0.0]
    aim = target + np.r_[rng.uniform(-c.target_jitter_m, c.target_jitter_m, 2), 0.0]
    by_fraction = c.towel_width_fraction_range is not None
    distance = float("nan") if by_fraction else float(rng.uniform(*c.distance_range_m))
    elevation = float(rng.uniform(*c.elevation_range_deg))
    azimuth = float(rng.uniform(*c.azimuth_range_deg))
    roll = float(rng.uniform(*c.roll_range_deg))
    draw: dict = dict(elevation_deg=elevation, azimuth_deg=azimuth, roll_deg=roll, target=aim.tolist())

    def width_fraction(d: float) -> float:
        uv, z = project(points, intr, look_at(aim, d, elevation, azimuth, roll))
        ok = z > 1e-6
        return float(np.ptp(uv[ok, 0]) / intr.width) if ok.any() else 0.0

    if by_fraction:
        d_lo, d_hi = c.distance_range_m
        f_lo, f_hi = c.towel_width_fraction_range
        near, far = width_fraction(d_lo), width_fraction(d_hi)   # the width shrinks with distance
        lo, hi = max(f_lo, far), min(f_hi, near)
        clipped = lo > hi
        if clipped:
            distance = d_lo if near < f_lo else d_hi
            fraction = near if near < f_lo else far
        else:
            fraction = float(np.exp(rng.uniform(np.log(lo), np.log(hi))))
            a, b = np.log(d_lo), np.log(d_hi)
            for _ in range(30):  # bisection on log distance: 1e-9 relative, ~0.2 ms for 200 vertices
                mid = 0.5 * (a + b)
                a, b = (mid, b) if width_fraction(float(np.exp(mid))) > fraction else (a, mid)
            distance = float(np.exp(0.5 * (a + b)))
        draw.update(target_width_fraction=fraction, fraction_clipped=bool(clipped))
    pose = look_at(aim, distance, elevation, azimuth, roll)
    draw.update(distance_m=distance, towel_width_fraction=width_fraction(distance))
    return pose, draw
