"""Heatmap -> points (and angles at those points), as in CeDiRNet-3DoF.

``peak_map`` is the dense, torch-traceable part (ReLU, Gaussian blur, local-maximum test
with max_pool2d, border exclusion) and can be exported to ONNX together with LocNet;
``detect_peaks`` adds the per-image selection (threshold, sort), which is post-processing.
Points are (x, y) in pixels of the heatmap, x = column, y = row.
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F


def gaussian_kernel1d(sigma: float, dtype: torch.dtype = torch.float32,
                      device: torch.device | None = None) -> torch.Tensor:
    """Normalised 1-D Gaussian of radius ceil(3 sigma), shape (2 r + 1,)."""
    radius = max(int(math.ceil(3.0 * sigma)), 1)
    offsets = torch.arange(-radius, radius + 1, dtype=dtype, device=device)
    kernel = torch.exp(-0.5 * (offsets / sigma) ** 2)
    return kernel / kernel.sum()


def blur(heatmap: torch.Tensor, sigma: float) -> torch.Tensor:
    """Separable Gaussian blur of (B, 1, H, W) with zero padding; sigma <= 0 returns the input.

    Each 1-D pass is a weighted sum of 2 r + 1 shifted views rather than a convolution: a
    one-channel conv2d with a 1 x 7 kernel is a poor fit for the CPU kernels (1.9 ms on a
    256x455 map here, against 0.8 ms for the sums, same values); it traces to ONNX alike."""
    if sigma <= 0:
        return heatmap
    kernel = gaussian_kernel1d(sigma, heatmap.dtype, heatmap.device).tolist()
    return _weighted_shifts(_weighted_shifts(heatmap, kernel, -1), kernel, -2)


def _weighted_shifts(values: torch.Tensor, kernel: list[float], dim: int) -> torch.Tensor:
    """sum_i kernel[i] * values shifted by i - r along ``dim`` (-1 or -2), zero-padded: the
    correlation with ``kernel`` (symmetric here, so also the convolution)."""
    radius = len(kernel) // 2
    padded = F.pad(values, (radius, radius, 0, 0) if dim == -1 else (0, 0, radius, radius))
    length = values.shape[dim]
    out = padded.narrow(dim, 0, length) * kernel[0]
    for offset in range(1, len(kernel)):
        out.add_(padded.narrow(dim, offset, length), alpha=kernel[offset])
    return out


def window_max(heatmap: torch.Tensor, window: int) -> torch.Tensor:
    """Maximum over each pixel's ``window`` x ``window`` neighbourhood (stride 1, same size),
    exactly ``F.max_pool2d(heatmap, window, 1, window // 2)`` but separable (the maximum
    over a square is the maximum of its row maxima), and each 1-D running maximum is built
    by doubling: log2(window) + 1 elementwise maxima of shifted views instead of a pool that
    compares every window element. On this CPU, for the 11 px window on a 256x480 map:
    0.3 ms, against 5.8 ms for two 1-D pools and 20 ms for the square pool."""
    if window == 1:
        return heatmap
    return _running_max(_running_max(heatmap, window, -1), window, -2)


def _running_max(values: torch.Tensor, window: int, dim: int) -> torch.Tensor:
    """Centred running maximum of odd length ``window`` along ``dim`` (-1 or -2), padded
    with -inf like max_pool2d; plain slicing and torch.maximum, so it traces to ONNX."""
    half = window // 2
    padding = (half, half, 0, 0) if dim == -1 else (0, 0, half, half)
    out = F.pad(values, padding, value=float("-inf"))
    span = 1   # out[i] = max(padded[i : i + span])
    while 2 * span <= window:
        out = torch.maximum(out.narrow(dim, 0, out.shape[dim] - span), out.narrow(dim, span, out.shape[dim] - span))
        span *= 2
    rest = window - span   # two overlapping spans cover the window
    if rest:
        out = torch.maximum(out.narrow(dim, 0, out.shape[dim] - rest), out.narrow(dim, rest, out.shape[dim] - rest))
    return out


def peak_map(heatmap: torch.Tensor, window: int = 11, border: int = 5,
             blur_sigma: float = 1.0) -> tuple[torch.Tensor, torch.Tensor]:
    """(B, 1, H, W) -> (smoothed heatmap, 0/1 local-maximum mask), both (B, 1, H, W).

    A pixel is a peak when it equals the maximum of its ``window`` x ``window``
    neighbourhood, is positive, and lies at least ``border`` pixels inside the image.
    """
    smooth, _, peaks, border = _interior_peaks(heatmap, window, border, blur_sigma)
    if peaks.numel() == 0:   # the border covers the whole map
        return smooth, torch.zeros_like(smooth)
    return smooth, F.pad(peaks.to(smooth.dtype), (border, border, border, border))


def _interior_peaks(heatmap: torch.Tensor, window: int, border: int, blur_sigma: float
                    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, int]:
    """(smoothed heatmap (B, 1, H, W), its interior ``border`` pixels inside the edges,
    the interior's boolean peak mask, the border clamped to >= 0): the maximum test runs
    only where a peak may be, and needs no border mask."""
    if heatmap.dim() != 4 or heatmap.shape[1] != 1:
        raise ValueError(f"peak detection expects a heatmap (B, 1, H, W), got {tuple(heatmap.shape)}")
    if window < 1 or window % 2 == 0:
        raise ValueError(f"peak window must be a positive odd number of pixels, got {window}")
    border = max(int(border), 0)
    smooth = blur(F.relu(heatmap), blur_sigma)

    def interior(values: torch.Tensor) -> torch.Tensor:
        height, width = values.shape[-2:]
        rows, cols = max(height - 2 * border, 0), max(width - 2 * border, 0)
        return values.narrow(-2, min(border, height), rows).narrow(-1, min(border, width), cols)

    inner = interior(smooth)
    return smooth, inner, (inner >= interior(window_max(smooth, window))) & (inner > 0), border


def detect_peaks(heatmap: torch.Tensor, threshold: float, window: int = 11, border: int = 5,
                 blur_sigma: float = 1.0) -> list[tuple[torch.Tensor, torch.Tensor]]:
    """Local maxima of a heatmap above ``threshold``.

    Args:
        heatmap: (B, 1, H, W) localizer output.
        threshold: minimum smoothed score of a peak.
        window: side of the non-maximum-suppression window in pixels (paper: 11).
        border: peaks closer than this to the image edge are dropped (paper: 5).
        blur_sigma: Gaussian blur before the maximum test (paper: 1).

    Returns:
        Per image: (points (K, 2) float x, y in pixels, scores (K,)), sorted by score,
        highest first. Of a plateau of equal maxima only the first pixel in row-major
        order is kept.
    """
    _, inner, peaks, border = _interior_peaks(heatmap, window, border, blur_sigma)
    results = []
    for inner_smooth, image_peaks in zip(inner[:, 0], peaks[:, 0]):
        rows, cols = torch.nonzero(image_peaks & (inner_smooth >= threshold), as_tuple=True)
        scores = inner_smooth[rows, cols]
        order = torch.argsort(scores, descending=True, stable=True)
        points = (torch.stack([cols[order], rows[order]], dim=1) + border).to(heatmap.dtype)
        scores = scores[order]
        points, scores = _drop_plateau_duplicates(points, scores, window)
        results.append((points, scores))
    return results


def _drop_plateau_duplicates(points: torch.Tensor, scores: torch.Tensor,
                             window: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Keep one pixel of each flat maximum: equal scores within the NMS window are one peak."""
    if points.shape[0] < 2:
        return points, scores
    half = window // 2
    close = (points[:, None, :] - points[None, :, :]).abs().amax(dim=-1) <= half
    same = scores[:, None] == scores[None, :]
    earlier = torch.ones_like(close).tril(diagonal=-1)
    duplicate = (close & same & earlier).any(dim=1)
    return points[~duplicate], scores[~duplicate]


def read_angles(orientation: torch.Tensor, points_per_image: list[torch.Tensor]) -> list[torch.Tensor]:
    """Approach angles (radians, ViCoS convention) read from the orientation field.

    Args:
        orientation: (B, 2, H, W) with channels (sin theta, cos theta).
        points_per_image: B tensors (K_i, 2) of (x, y) pixels; rounded to the nearest pixel
            and clamped into the image.

    Returns:
        B tensors (K_i,) of theta = atan2(sin, cos) in (-pi, pi].
    """
    if orientation.dim() != 4 or orientation.shape[1] != 2:
        raise ValueError(f"read_angles expects orientation (B, 2, H, W), got {tuple(orientation.shape)}")
    if len(points_per_image) != orientation.shape[0]:
        raise ValueError(f"read_angles got {len(points_per_image)} point sets for a batch of {orientation.shape[0]}")
    height, width = orientation.shape[-2:]
    angles = []
    for field, points in zip(orientation, points_per_image):
        points = torch.as_tensor(points, device=orientation.device)
        if points.numel() == 0:
            angles.append(orientation.new_zeros((0,)))
            continue
        cols = torch.round(points[:, 0]).long().clamp(0, width - 1)
        rows = torch.round(points[:, 1]).long().clamp(0, height - 1)
        angles.append(torch.atan2(field[0, rows, cols], field[1, rows, cols]))
    return angles
