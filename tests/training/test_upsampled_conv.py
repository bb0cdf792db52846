"""The heads' low-resolution form of "bilinear upsampling, then a 3x3 convolution" is the
same function as the plain layers, values and gradients, at every border and factor."""

from __future__ import annotations

import pytest
import torch
import torch.nn.functional as F
from torch import nn

from training.models import build_dense_regnet
from training.models.upsampled_conv import phase_kernels, upsampled_conv3x3


def plain(x: torch.Tensor, weight: torch.Tensor, bias: torch.Tensor | None, factor: int) -> torch.Tensor:
    return F.conv2d(F.interpolate(x, scale_factor=float(factor), mode="bilinear", align_corners=False),
                    weight, bias, padding=1)


@pytest.mark.parametrize("factor", [2, 3, 4])
@pytest.mark.parametrize("size", [(2, 2), (5, 7), (16, 16), (3, 9)])
@pytest.mark.parametrize("with_bias", [True, False])
def test_values_and_gradients_match_the_plain_layers(factor, size, with_bias):
    generator = torch.Generator().manual_seed(factor * 100 + size[0] * 10 + size[1])
    x = torch.randn(2, 5, *size, dtype=torch.float64, generator=generator, requires_grad=True)
    weight = torch.randn(3, 5, 3, 3, dtype=torch.float64, generator=generator, requires_grad=True)
    bias = torch.randn(3, dtype=torch.float64, generator=generator, requires_grad=True) if with_bias else None
    fast, reference = upsampled_conv3x3(x, weight, bias, factor), plain(x, weight, bias, factor)
    assert fast.shape == reference.shape == (2, 3, size[0] * factor, size[1] * factor)
    torch.testing.assert_close(fast, reference, rtol=0, atol=1e-12)
    upstream = torch.randn(reference.shape, dtype=torch.float64, generator=generator)
    inputs = [t for t in (x, weight, bias) if t is not None]
    for got, expected in zip(torch.autograd.grad(fast, inputs, upstream),
                             torch.autograd.grad(reference, inputs, upstream)):
        torch.testing.assert_close(got, expected, rtol=0, atol=1e-11)


def test_phase_kernels_of_a_centre_tap_are_the_bilinear_weights():
    """A kernel that copies its centre pixel turns into the interpolation itself: the phase
    kernels of row phase 0 at factor 4 weigh the row above by 3/8 and the own row by 5/8."""
    weight = torch.zeros(1, 1, 3, 3, dtype=torch.float64)
    weight[0, 0, 1, 1] = 1.0
    kernels = phase_kernels(weight, 4).view(4, 4, 3, 3)  # [row phase, column phase, dy, dx]
    rows = kernels.sum(dim=-1)[:, 0]  # column phase 0, summed over dx: the vertical weights
    expected = torch.tensor([[3, 5, 0], [1, 7, 0], [0, 7, 1], [0, 5, 3]], dtype=torch.float64) / 8
    torch.testing.assert_close(rows, expected)


def test_dense_regnet_heads_compute_what_their_modules_describe():
    """The head keeps its three modules (checkpoint keys unchanged) and its output is theirs
    applied in order, channels_last included."""
    torch.manual_seed(0)
    model = build_dense_regnet("test_convnext", in_channels=4, pyramid_channels=32,
                               segmentation_channels=32).eval().to(memory_format=torch.channels_last)
    head = model.direction_head
    assert [type(m) for m in head] == [type(head[0]), nn.Upsample, nn.Conv2d]
    assert {"direction_head.2.weight", "direction_head.2.bias"} <= set(model.state_dict())
    features = torch.randn(2, 32, 9, 13).contiguous(memory_format=torch.channels_last)
    with torch.no_grad():
        expected = head[2](head[1](head[0](features)))
        torch.testing.assert_close(head(features), expected, rtol=1e-5, atol=1e-5)
