"""Sensor effects: camera (exposure, white balance, noise, blur, JPEG) and a Kinect-V2-like depth model.

They act on copies of the rendered images only; labels are computed from the clean render.
"""

from __future__ import annotations

import cv2
import numpy as np

from simgen.config import EffectsConfig

DEPTH_NOISE_MODELS = ("none", "kinect_v2")

_GAMMA = 2.2  # sRGB-like display gamma: exposure and white balance act on linear intensity


def photometric_gains(rng: np.random.Generator, cfg: EffectsConfig) -> tuple[np.ndarray, dict]:
    """Per-channel gains (3,) on linear RGB intensity: exposure times white balance, and what was drawn.

    White balance is a log-gain shift along the amber-blue axis (red up, blue down: the
    error an auto white balance makes when it misjudges the colour temperature) plus a
    small green-magenta tint; exposure scales all three channels.
    """
    gains = np.ones(3)
    applied: dict = {}
    if rng.random() < cfg.exposure_probability:
        exposure = float(rng.uniform(*cfg.exposure_range))
        gains *= exposure
        applied["exposure_gain"] = exposure
    if rng.random() < cfg.white_balance_probability:
        shift = float(rng.uniform(*cfg.white_balance_shift_range))
        tint = float(rng.uniform(*cfg.white_balance_tint_range))
        balance = np.exp([shift, tint, -shift])
        gains *= balance
        applied["white_balance_gains"] = balance.tolist()
    return gains, applied


def apply_gains(rgb: np.ndarray, gains: np.ndarray) -> np.ndarray:
    """uint8 (H, W, 3) with per-channel gains applied to linear intensity, clipped at white.

    One 256-entry table per channel (decode, scale, clip, encode), so the cost is a lookup
    per pixel rather than two powers of a float image.
    """
    levels = (np.arange(256, dtype=np.float64) / 255.0) ** _GAMMA
    table = np.clip(levels[:, None] * np.asarray(gains, dtype=np.float64)[None, :], 0.0, 1.0) ** (1.0 / _GAMMA)
    return cv2.LUT(np.ascontiguousarray(rgb), (table * 255.0 + 0.5).astype(np.uint8).reshape(256, 1, 3))


def apply_camera_effects(rgb: np.ndarray, rng: np.random.Generator, cfg: EffectsConfig) -> tuple[np.ndarray, dict]:
    """uint8 (H, W, 3) -> uint8 (H, W, 3) and a dict of what was applied.

    Order as in a camera: exposure and white balance (each with its own probability), then,
    on a ``cfg.probability`` fraction of the samples, blur, noise and JPEG re-encoding.
    """
    gains, applied = photometric_gains(rng, cfg)
    out = apply_gains(rgb, gains) if applied else rgb
    if cfg.probability <= 0 or rng.random() >= cfg.probability:
        return out, applied
    img = out.astype(np.float32) / 255.0
    if rng.random() < cfg.blur_probability:
        sigma = float(rng.uniform(*cfg.blur_sigma_range))
        img = cv2.GaussianBlur(img, (0, 0), sigma)
        applied["blur_sigma"] = sigma
    sigma_n = float(rng.uniform(*cfg.noise_sigma_range))
    if sigma_n > 0:
        img = img + rng.normal(0.0, sigma_n / 255.0, img.shape).astype(np.float32)
        applied["noise_sigma"] = sigma_n
    out = (np.clip(img, 0, 1) * 255 + 0.5).astype(np.uint8)
    if rng.random() < cfg.jpeg_probability:
        quality = int(rng.integers(cfg.jpeg_quality_range[0], cfg.jpeg_quality_range[1] + 1))
        ok, buf = cv2.imencode(".jpg", out[..., ::-1], [cv2.IMWRITE_JPEG_QUALITY, quality])
        if ok:
            out = np.ascontiguousarray(cv2.imdecode(buf, cv2.IMREAD_COLOR)[..., ::-1])
            applied["jpeg_quality"] = quality
    return out, applied


def kinect_v2_depth(depth_m: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Kinect-V2-like depth (metres, 0 = no reading) from a clean depth map (H, W).

    Model: axial Gaussian noise growing with range (about 1.5 mm at 0.8 m, after the
    published ToF characterisations), lateral jitter at depth edges, "flying pixel"
    dropouts where depth jumps, a few random dropouts, and 1 mm quantisation.
    """
    d = depth_m.astype(np.float64).copy()
    valid = d > 0
    sigma = 0.0012 + 0.0005 * np.square(np.maximum(d - 0.5, 0.0))
    d = d + rng.normal(0.0, 1.0, d.shape) * sigma
    gy, gx = np.gradient(np.where(valid, depth_m, 0.0))
    edges = np.hypot(gx, gy) > 0.01
    drop = (edges & (rng.random(d.shape) < 0.6)) | (rng.random(d.shape) < 0.002) | ~valid
    d = np.round(d * 1000.0) / 1000.0
    d[drop] = 0.0
    return d.astype(np.float32)
