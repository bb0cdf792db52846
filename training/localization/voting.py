"""A training-free localizer: every pixel votes for the points its direction vector hits.

A corner is a sink of the direction field: all vectors around it point at it. Pixel q
with unit vector u(q) votes for every point p within ``radius`` pixels, with weight
u(q) . (p - q) / |p - q| (+1 when q points straight at p, -1 straight away). Summing
those votes is a cross-correlation of the field with a fixed radial kernel, so it runs as
one conv2d (torch-traceable, ONNX-exportable, no scatter, no learning). The sum is
divided by the local field magnitude (clamped from below), so the heatmap is about 1 at a
perfect sink even where part of the window has no field, and about 0 in uniform flow.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn


class VotingLocalizer(nn.Module):
    """Direction field (B, >=2, H, W) -> heatmap (B, 1, H, W) in about [-1, 1]; 1 = perfect sink."""

    def __init__(self, radius: int = 12, min_support: float = 0.25) -> None:
        super().__init__()
        if radius < 1:
            raise ValueError(f"voting radius must be >= 1 pixel, got {radius}")
        self.radius = int(radius)
        self.min_support = float(min_support)
        offsets = torch.arange(-radius, radius + 1, dtype=torch.float32)
        oy, ox = torch.meshgrid(offsets, offsets, indexing="ij")
        rho = torch.sqrt(ox**2 + oy**2)
        inside = ((rho >= 1) & (rho <= radius)).float()
        safe = rho.clamp_min(1e-6)
        # conv2d computes out(p) = sum_o K(o) in(p + o): the voter is q = p + o, and the
        # direction from the voter to p is -o / |o|.
        kernel = torch.stack([-ox / safe * inside, -oy / safe * inside, inside])  # (3, k, k)
        vote = kernel[:2][None]  # (1, 2, k, k): u . (p - q)/|p - q|
        support = kernel[2][None, None].expand(1, 1, *kernel.shape[1:]).clone()  # (1, 1, k, k)
        self.register_buffer("vote_kernel", vote, persistent=False)
        self.register_buffer("support_kernel", support, persistent=False)
        self.register_buffer("kernel_mass", inside.sum(), persistent=False)

    def forward(self, direction: torch.Tensor) -> torch.Tensor:
        if direction.dim() != 4 or direction.shape[1] < 2:
            raise ValueError(f"VotingLocalizer expects a direction field (B, >=2, H, W), got {tuple(direction.shape)}")
        field = direction[:, :2]
        votes = F.conv2d(field, self.vote_kernel.to(field.dtype), padding=self.radius)
        magnitude = torch.linalg.vector_norm(field, dim=1, keepdim=True)
        support = F.conv2d(magnitude, self.support_kernel.to(field.dtype), padding=self.radius)
        return votes / support.clamp_min(self.min_support * self.kernel_mass)
