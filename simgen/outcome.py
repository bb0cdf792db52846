"""The result of one sampling attempt, as handed to the runner that writes datasets."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

#: Every reason an attempt can be rejected for; the runner counts rejections by these names.
REJECTION_REASONS = (
    "nan",               # the integrator produced NaN/Inf or MuJoCo reset an unstable state
    "exploded",          # velocities or positions became physically absurd
    "penetration",       # towel or clutter sank into the table or into each other
    "not_settled",       # still moving when the simulated-time budget ran out
    "off_table",         # the towel (or part of it) left the table top
    "no_towel_in_view",  # the camera sees (almost) none of the towel
    "class_missed",      # ended outside the target classes (crumple.reject_missed_class; the ViCoS stand-in)
)


@dataclass
class SampleOutcome:
    """One attempt at sample ``index``; images are None when the attempt was rejected.

    Shapes and units: rgb uint8 (H, W, 3); depth_m float32 (H, W) in metres along the
    optical axis (0 = no reading when a depth-noise model drops a pixel); towel_mask bool
    (H, W); instance_mask uint8 (H, W) with 0 = background/table, 1 = towel, 2.. = clutter
    objects; points float64 (N, 4) rows (x1, y1, x2, y2) in pixels for VISIBLE corners only.
    """

    accepted: bool
    rejection_reason: str | None = None
    rgb: np.ndarray | None = None
    depth_m: np.ndarray | None = None
    towel_mask: np.ndarray | None = None
    instance_mask: np.ndarray | None = None
    points: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    meta: dict[str, Any] = field(default_factory=dict)
    timing: dict[str, float] = field(default_factory=dict)

    @classmethod
    def rejected(cls, reason: str, meta: dict[str, Any], timing: dict[str, float]) -> SampleOutcome:
        if reason not in REJECTION_REASONS:
            raise ValueError(f"unknown rejection reason {reason!r}; expected one of {REJECTION_REASONS}")
        return cls(accepted=False, rejection_reason=reason, meta=meta, timing=timing)
