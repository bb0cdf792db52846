"""Heatmap baselines of Table IV: cloth keypoints (Lips et al. 2024) and CenterNet.

Both regress a corner heatmap with :class:`training.models.KeypointNet` and, here, the
approach angle as (sin theta, cos theta) in a 2-channel head read at each peak (the same
read-out CeDiRNet uses, training.localization.read_angles).

* :class:`HeatmapMethod`, cloth keypoints: full-resolution Gaussian heatmaps (sigma in
  input pixels), a positive-weighted binary cross-entropy, the repository's peak detection
  (training.localization.detect_peaks) on the sigmoid.
* :class:`CenterNetMethod`: a stride-4 heatmap whose Gaussians are centred on each
  corner's cell, the penalty-reduced pixel focal loss of CenterNet (alpha 2, beta 4,
  normalised by the number of corners), an L1 sub-pixel offset at the corner cells, and
  3x3 max-pool peaks; a point is 4 (cell + offset).

Stride-s coordinates: input point x maps to u = x / s; its cell is floor(u) and its
offset u - floor(u) in [0, 1); decoding inverts exactly this (x = s (cell + offset)).
"""

from __future__ import annotations

from typing import Any

import torch
import torch.nn.functional as F
from torch import nn

from training.methods.base import Decoded, Method, TargetBuilder, as_decoded
from training.targets import check_size

# ----------------------------------------------------------------------------- targets


class KeypointTargets:
    """Per-item targets of the heatmap methods (picklable, so data workers can run it).

    Args:
        stride: output stride of the model (1: cloth keypoints, 4: CenterNet).
        sigma: Gaussian sigma in OUTPUT pixels.
        angle_radius: the angle head is supervised within this many output pixels of the
            nearest corner (cloth keypoints); CenterNet supervises only the corner cells.
        centre_on_cell: centre each Gaussian on the corner's integer cell (CenterNet:
            the peak is then exactly 1 there, which the focal loss counts as the positive)
            instead of the exact sub-pixel position.
        with_offset: also return the sub-pixel ``offset`` (2, h, w) and ``center_mask``.

    Returns (from ``__call__(corners (N, 2), angles (N,), size)`` with ``size`` = (width,
    height) of the input, at h = ceil(height / stride), w = ceil(width / stride)):
    ``heatmap`` (1, h, w) in [0, 1],
    ``angle`` (2, h, w) sin/cos of the nearest corner, ``angle_mask`` (1, h, w), and with
    ``with_offset`` ``offset`` (2, h, w) and ``center_mask`` (1, h, w).
    """

    def __init__(self, stride: int = 1, sigma: float = 2.0, angle_radius: float = 4.0, centre_on_cell: bool = False,
                 with_offset: bool = False) -> None:
        if stride < 1 or sigma <= 0:
            raise ValueError(f"keypoint targets need stride >= 1 and sigma > 0, got stride={stride}, sigma={sigma}")
        self.stride, self.sigma, self.angle_radius = int(stride), float(sigma), float(angle_radius)
        self.centre_on_cell, self.with_offset = bool(centre_on_cell), bool(with_offset)

    def __call__(self, corners: torch.Tensor, angles: torch.Tensor, size: tuple[int, int]
                 ) -> dict[str, torch.Tensor]:
        width, height = check_size(size, "KeypointTargets")
        corners = torch.as_tensor(corners, dtype=torch.float32).reshape(-1, 2)
        angles = torch.as_tensor(angles, dtype=torch.float32).reshape(-1)
        h, w = -(-height // self.stride), -(-width // self.stride)
        targets = {"heatmap": torch.zeros(1, h, w), "angle": torch.zeros(2, h, w), "angle_mask": torch.zeros(1, h, w)}
        if self.with_offset:
            targets["offset"] = torch.zeros(2, h, w)
            targets["center_mask"] = torch.zeros(1, h, w)
        if corners.shape[0] == 0:
            return targets
        scaled = corners / self.stride
        cells = torch.floor(scaled)
        centres = cells if self.centre_on_cell else scaled
        ys = torch.arange(h, dtype=torch.float32)[None, :, None]
        xs = torch.arange(w, dtype=torch.float32)[None, None, :]
        squared = (xs - centres[:, 0, None, None]) ** 2 + (ys - centres[:, 1, None, None]) ** 2  # (N, h, w)
        targets["heatmap"][0] = torch.exp(-squared / (2 * self.sigma**2)).amax(dim=0)
        nearest_distance, nearest = squared.min(dim=0)
        targets["angle"][0] = torch.sin(angles)[nearest]
        targets["angle"][1] = torch.cos(angles)[nearest]
        if self.with_offset:
            inside = (cells[:, 0] >= 0) & (cells[:, 0] < w) & (cells[:, 1] >= 0) & (cells[:, 1] < h)
            cols, rows = cells[inside, 0].long(), cells[inside, 1].long()
            targets["offset"][:, rows, cols] = (scaled[inside] - cells[inside]).T
            targets["center_mask"][0, rows, cols] = 1.0
            targets["angle_mask"] = targets["center_mask"].clone()
        else:
            targets["angle_mask"][0] = (nearest_distance <= self.angle_radius**2).float()
        return targets


# ----------------------------------------------------------------------------- losses


def masked_l1(predicted: torch.Tensor, target: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Mean L1 over the channels of (B, C, h, w) where ``mask`` (B, 1, h, w) is 1; 0 without mask."""
    count = mask.sum() * predicted.shape[1]
    return ((predicted - target).abs() * mask).sum() / count.clamp(min=1.0)


def focal_loss(logits: torch.Tensor, target: torch.Tensor, alpha: float = 2.0, beta: float = 4.0) -> torch.Tensor:
    """CenterNet's penalty-reduced pixel focal loss on (B, 1, h, w) logits and Gaussian
    targets (positives where target == 1), summed and divided by the number of positives."""
    probability = torch.sigmoid(logits).clamp(1e-4, 1 - 1e-4)
    positive = target.eq(1.0).float()
    positive_term = -torch.log(probability) * (1 - probability) ** alpha * positive
    negative_term = -torch.log(1 - probability) * probability**alpha * (1 - target) ** beta * (1 - positive)
    return (positive_term.sum() + negative_term.sum()) / positive.sum().clamp(min=1.0)


def weighted_bce(logits: torch.Tensor, target: torch.Tensor, positive_weight: float) -> torch.Tensor:
    """Binary cross-entropy with per-pixel weight 1 + positive_weight * target, normalised by
    the weights' sum."""
    weight = 1.0 + positive_weight * target
    return (F.binary_cross_entropy_with_logits(logits, target, reduction="none") * weight).sum() / weight.sum()


#: Heatmap terms a keypoint loss can use (``heatmap_loss=``).
HEATMAP_TERMS = ("weighted_bce", "focal")


def check_heatmap_term(name: str) -> str:
    """``name`` if it is one of :data:`HEATMAP_TERMS`; ValueError naming ``loss.heatmap_loss`` otherwise."""
    if name not in HEATMAP_TERMS:
        raise ValueError(f"loss.heatmap_loss must be one of {HEATMAP_TERMS}, got {name!r}")
    return name


def heatmap_term(name: str, logits: torch.Tensor, target: torch.Tensor, positive_weight: float,
                 alpha: float = 2.0, beta: float = 4.0) -> torch.Tensor:
    """One of :data:`HEATMAP_TERMS` on (B, 1, h, w) logits, so either heatmap method can be
    trained with the other's loss."""
    if name == "focal":
        return focal_loss(logits, target, alpha, beta)
    return weighted_bce(logits, target, positive_weight)


class HeatmapLoss(nn.Module):
    """The heatmap term plus ``angle_weight`` x masked L1 on the angle head.

    ``heatmap_loss="weighted_bce"``: the cloth-keypoints method's binary cross-entropy, here
    with per-pixel weight 1 + positive_weight * target (the authors' code trains it
    unweighted): corners cover well under 1 % of the pixels, and unweighted BCE first learns
    "no corner anywhere".
    ``heatmap_loss="focal"``: CenterNet's penalty-reduced focal loss, which needs targets
    that are exactly 1 at each corner's pixel (``HeatmapMethod(centre_on_pixel=True)``)."""

    def __init__(self, positive_weight: float = 10.0, angle_weight: float = 1.0, predict_angle: bool = True,
                 heatmap_loss: str = "weighted_bce") -> None:
        super().__init__()
        self.positive_weight, self.angle_weight, self.predict_angle = float(positive_weight), float(angle_weight), \
            bool(predict_angle)
        self.heatmap_loss = check_heatmap_term(heatmap_loss)

    def forward(self, outputs: dict[str, torch.Tensor], targets: dict[str, torch.Tensor]
                ) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        heatmap = heatmap_term(self.heatmap_loss, outputs["heatmap"], targets["heatmap"], self.positive_weight)
        parts = {"loss_heatmap": heatmap}
        total = heatmap
        if self.predict_angle and "angle" in outputs:
            parts["loss_angle"] = masked_l1(outputs["angle"], targets["angle"], targets["angle_mask"])
            total = total + self.angle_weight * parts["loss_angle"]
        return total, parts


class CenterNetLoss(nn.Module):
    """Focal loss on the heatmap + ``offset_weight`` x L1 offset + ``angle_weight`` x L1
    angle, the last two at the corner cells only (CenterNet: offset weight 1).
    ``heatmap_loss="weighted_bce"`` swaps the focal term for the cloth-keypoints loss
    (``positive_weight`` as in :class:`HeatmapLoss`), to tell the loss's share of the two
    methods' gap from the output stride's."""

    def __init__(self, offset_weight: float = 1.0, angle_weight: float = 1.0, predict_angle: bool = True,
                 alpha: float = 2.0, beta: float = 4.0, heatmap_loss: str = "focal",
                 positive_weight: float = 10.0) -> None:
        super().__init__()
        self.offset_weight, self.angle_weight, self.predict_angle = float(offset_weight), float(angle_weight), \
            bool(predict_angle)
        self.alpha, self.beta = float(alpha), float(beta)
        self.heatmap_loss, self.positive_weight = check_heatmap_term(heatmap_loss), float(positive_weight)

    def forward(self, outputs: dict[str, torch.Tensor], targets: dict[str, torch.Tensor]
                ) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        heatmap = heatmap_term(self.heatmap_loss, outputs["heatmap"], targets["heatmap"], self.positive_weight,
                               self.alpha, self.beta)
        parts = {"loss_heatmap": heatmap,
                 "loss_offset": masked_l1(outputs["offset"], targets["offset"], targets["center_mask"])}
        total = parts["loss_heatmap"] + self.offset_weight * parts["loss_offset"]
        if self.predict_angle and "angle" in outputs:
            parts["loss_angle"] = masked_l1(outputs["angle"], targets["angle"], targets["center_mask"])
            total = total + self.angle_weight * parts["loss_angle"]
        return total, parts


# ----------------------------------------------------------------------------- methods


def _read_angle(field: torch.Tensor, cells: torch.Tensor) -> torch.Tensor:
    """theta = atan2(sin, cos) of a (2, h, w) field at integer (K, 2) (x, y) cells."""
    if cells.numel() == 0:
        return field.new_zeros((0,))
    cols = cells[:, 0].long().clamp(0, field.shape[-1] - 1)
    rows = cells[:, 1].long().clamp(0, field.shape[-2] - 1)
    return torch.atan2(field[0, rows, cols], field[1, rows, cols])


class HeatmapMethod(Method):
    """Cloth keypoints (Lips et al. 2024): full-resolution Gaussian heatmaps.

    Args:
        sigma: Gaussian sigma in input pixels (2 at 256 px, 4-6 at 768 px).
        angle_radius: pixels around a corner where the angle head is trained.
        predict_angle: read angles from the model's ``angle`` head.
        peak_options: :func:`training.localization.detect_peaks` options; default window
            11 and border 5 as CeDiRNet's, no blur (the heatmap is already smooth).
        centre_on_pixel: centre each Gaussian on the corner's integer pixel (floor, as
            CenterNet's cells), so the target is exactly 1 there (what
            ``loss.heatmap_loss=focal`` counts as the positive); the decoded point is that
            pixel, under 1 px from the corner along each axis.
    """

    name = "heatmap"

    def __init__(self, sigma: float = 2.0, angle_radius: float = 4.0, predict_angle: bool = True,
                 peak_options: dict[str, Any] | None = None, centre_on_pixel: bool = False) -> None:
        self.targets = KeypointTargets(stride=1, sigma=sigma, angle_radius=angle_radius,
                                       centre_on_cell=centre_on_pixel)
        self.predicts_angle = bool(predict_angle)
        self.peak_options = {"window": 11, "border": 5, "blur_sigma": 0.0, **(peak_options or {})}

    def target_builder(self) -> TargetBuilder:
        return self.targets

    def detect(self, model: nn.Module, image: torch.Tensor, threshold: float) -> list[Decoded]:
        from training.localization import detect_peaks

        outputs = model(image)
        peaks = detect_peaks(torch.sigmoid(outputs["heatmap"].float()), threshold, **self.peak_options)
        decoded = []
        for i, (points, scores) in enumerate(peaks):
            angles = _read_angle(outputs["angle"][i].float(), torch.round(points)) \
                if self.predicts_angle and "angle" in outputs else None
            decoded.append(as_decoded(points, scores, angles))
        return decoded

    def log_images(self, writer: Any, batch: dict[str, Any], outputs: dict[str, torch.Tensor], step: int) -> None:
        writer.add_image("heatmap/predicted", torch.sigmoid(outputs["heatmap"][0].detach().float()).cpu(), step)
        writer.add_image("heatmap/true", batch["targets"]["heatmap"][0].float(), step)
        super().log_images(writer, batch, outputs, step)


class CenterNetMethod(HeatmapMethod):
    """CenterNet-style: stride-4 heatmap + sub-pixel offset + focal loss (+ angle).

    Args:
        sigma: Gaussian sigma in OUTPUT (stride-4) cells; CenterNet derives it from the
            object size, and our objects are points, so it is fixed (1 cell = 4 px).
        predict_angle: read angles from the ``angle`` head at the peak cell.
        peak_options: default 3x3 max-pool, no border, no blur (CenterNet's decoding).
    """

    name = "centernet"
    stride = 4

    def __init__(self, sigma: float = 1.0, predict_angle: bool = True,
                 peak_options: dict[str, Any] | None = None) -> None:
        self.targets = KeypointTargets(stride=self.stride, sigma=sigma, centre_on_cell=True, with_offset=True)
        self.predicts_angle = bool(predict_angle)
        self.peak_options = {"window": 3, "border": 0, "blur_sigma": 0.0, **(peak_options or {})}

    def detect(self, model: nn.Module, image: torch.Tensor, threshold: float) -> list[Decoded]:
        from training.localization import detect_peaks

        outputs = model(image)
        peaks = detect_peaks(torch.sigmoid(outputs["heatmap"].float()), threshold, **self.peak_options)
        decoded = []
        for i, (cells, scores) in enumerate(peaks):
            offset = outputs["offset"][i].float()
            cols, rows = cells[:, 0].long(), cells[:, 1].long()
            points = (cells + offset[:, rows, cols].T) * self.stride
            angles = _read_angle(outputs["angle"][i].float(), cells) \
                if self.predicts_angle and "angle" in outputs else None
            decoded.append(as_decoded(points, scores, angles))
        return decoded
