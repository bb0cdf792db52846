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

from simgen.config import ConfigError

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


def look_at(target: np.ndarray, distance: float, elevation_deg: float, azimuth_deg: float) -> CameraPose:
    """Camera ``distance`` from ``target``, ``elevation`` above the table plane, at ``azimuth``.

    Image 'right' is the horizontal direction perpendicular to the azimuth, which stays
    well defined at 90 degrees elevation (straight down).
    """
    el, az = np.radians(elevation_deg), np.radians(azimuth_deg)
    target = np.asarray(target, dtype=np.float64)
    offset = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    centre = target + distance * offset
    forward = -offset
    right = np.array([-np.sin(az), np.cos(az), 0.0])
    down = np.cross(forward, right)
    return CameraPose(R=np.stack([right, down, forward], axis=1), t=centre)


def project(points_world: np.ndarray, intr: Intrinsics, pose: CameraPose) -> tuple[np.ndarray, np.ndarray]:
    """World points (N, 3) -> pixels (N, 2) as (u, v) and depth (N,) in metres along the optical axis."""
    cam = (np.atleast_2d(points_world) - pose.t) @ pose.R
    z = cam[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        u = intr.cx + intr.fx * cam[:, 0] / z
        v = intr.cy + intr.fy * cam[:, 1] / z
    return np.stack([u, v], axis=1), z


def sample_pose(rng: np.random.Generator, target: np.ndarray, distance_range: tuple[float, float],
                elevation_range: tuple[float, float], azimuth_range: tuple[float, float],
                jitter_m: float) -> tuple[CameraPose, dict]:
    """A random viewpoint looking at ``target`` (plus horizontal jitter); returns the pose and its draw."""
    aim = np.asarray(target, dtype=np.float64) + np.r_[rng.uniform(-jitter_m, jitter_m, 2), 0.0]
    distance = rng.uniform(*distance_range)
    elevation = rng.uniform(*elevation_range)
    azimuth = rng.uniform(*azimuth_range)
    pose = look_at(aim, distance, elevation, azimuth)
    return pose, dict(distance_m=distance, elevation_deg=elevation, azimuth_deg=azimuth, target=aim.tolist())
