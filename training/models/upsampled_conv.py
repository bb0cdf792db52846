"""A 3x3 convolution of a bilinearly upsampled map, computed at the low resolution.

DenseRegNet's heads upsample 32 feature channels by 4 and then convolve them down to 2 or 3
outputs at full resolution. On a CPU that last convolution is the slowest layer of a training
step: few output channels over many pixels is the shape oneDNN handles worst, and the
upsampled 32-channel map is built, stored and back-propagated only to be reduced.

Both steps are linear, so their composition is one convolution of the low-resolution map
with ``factor**2`` phase kernels (one per sub-pixel position), followed by a pixel shuffle.
The phase kernels are a fixed linear function of the 3x3 kernel, recomputed at every call,
so the parameters, their gradients and the checkpoints stay those of the plain layers. The
phase form pads by replication (bilinear upsampling clamps at the border), while the plain
convolution pads the upsampled map with zeros; the outermost ring of outputs is therefore
recomputed the plain way on thin strips. The result equals ``conv2d(interpolate(x))`` up to
float rounding.
"""

from __future__ import annotations

import functools

import torch
import torch.nn.functional as F

#: Low-resolution neighbours a full-resolution 3x3 window reaches, for every factor >= 2.
_TAPS = (-1, 0, 1)


@functools.lru_cache(maxsize=8)
def _bilinear_taps(factor: int) -> torch.Tensor:
    """(factor, 3, 3) weights: [phase r, kernel tap t, low-res offset d] -> the weight of
    ``x[k + d]`` in the upsampled value at full-resolution index ``factor * k + r + t``.

    Read off PyTorch's own interpolation of unit impulses at interior positions, so the
    phase form cannot drift from ``F.interpolate``'s convention (align_corners=False)."""
    centre, length = 3, 7
    impulses = torch.eye(length, dtype=torch.float64).view(length, 1, length)
    upsampled = F.interpolate(impulses, scale_factor=factor, mode="linear", align_corners=False)[:, 0]
    taps = torch.zeros(factor, len(_TAPS), len(_TAPS), dtype=torch.float64)
    for phase in range(factor):
        for t_index, tap in enumerate(_TAPS):
            column = upsampled[:, factor * centre + phase + tap]
            for d_index, offset in enumerate(_TAPS):
                taps[phase, t_index, d_index] = column[centre + offset]
            if abs(float(column.sum()) - float(taps[phase, t_index].sum())) > 1e-12:
                raise AssertionError(f"bilinear x{factor} reaches beyond one low-resolution neighbour")
    return taps


def phase_kernels(weight: torch.Tensor, factor: int) -> torch.Tensor:
    """(O, I, 3, 3) kernel -> (O * factor**2, I, 3, 3) low-resolution kernels, channel order
    ``o * factor**2 + row_phase * factor + column_phase`` (``F.pixel_shuffle``'s)."""
    taps = _bilinear_taps(factor).to(dtype=weight.dtype, device=weight.device)
    out_channels, in_channels = weight.shape[:2]
    kernels = torch.einsum("oiyx,rya,sxb->orsiab", weight, taps, taps)
    return kernels.reshape(out_channels * factor * factor, in_channels, 3, 3)


def _plain(x: torch.Tensor, weight: torch.Tensor, bias: torch.Tensor | None, factor: int) -> torch.Tensor:
    upsampled = F.interpolate(x, scale_factor=float(factor), mode="bilinear", align_corners=False)
    return F.conv2d(upsampled, weight, bias, padding=1)


def upsampled_conv3x3(x: torch.Tensor, weight: torch.Tensor, bias: torch.Tensor | None,
                      factor: int) -> torch.Tensor:
    """``conv2d(interpolate(x, x factor, bilinear), weight, bias, padding=1)`` without
    building the upsampled map (see the module docstring)."""
    if weight.shape[-2:] != (3, 3) or factor < 2 or min(x.shape[-2:]) < 2:
        return _plain(x, weight, bias, factor)
    phase_bias = None if bias is None else bias.repeat_interleave(factor * factor)
    phases = F.conv2d(F.pad(x, (1, 1, 1, 1), mode="replicate"), phase_kernels(weight, factor), phase_bias)
    y = F.pixel_shuffle(phases, factor)
    # The outer ring: the plain path on two low-resolution rows (columns) at each border,
    # which is all that the first and last full-resolution rows (columns) depend on.
    top = _plain(x[:, :, :2], weight, bias, factor)[:, :, :1]
    bottom = _plain(x[:, :, -2:], weight, bias, factor)[:, :, -1:]
    y = torch.cat([top, y[:, :, 1:-1], bottom], dim=2)
    left = _plain(x[..., :2], weight, bias, factor)[..., :1]
    right = _plain(x[..., -2:], weight, bias, factor)[..., -1:]
    return torch.cat([left, y[..., 1:-1], right], dim=3)
