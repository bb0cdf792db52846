"""Fold inference-time BatchNorm into the convolution before it.

A frozen network's BatchNorm is an affine map per channel, so it can be merged into the
weights and bias of the convolution that feeds it. For LocNet, which runs on the full
direction field of every frame, its twelve BatchNorms were about a quarter of its CPU time
(24 Dec 2026, 480x256, one thread, the field in channels_last as DenseRegNet returns it):
folded, LocNet with the distance gate took 17.7 ms instead of 24.6 (timed in one process,
interleaved). DenseRegNet's MobileNetV2 encoder has 51 BatchNorms inside timm's blocks;
folded, the whole network ran at 0.92x the time (25 Dec 2026, same setting, median of 12
interleaved rounds). The outputs agree to float rounding (about 1e-6).

Two places hold conv -> BatchNorm pairs: consecutive layers of an nn.Sequential, and the
named attributes of the timm blocks in ``TIMM_PAIRS``, whose forward applies the BatchNorm
to the convolution's output and nothing else reads that output. Since a block's forward
belongs to timm, :func:`fold_batch_norms` can check the copy against the original on an
example input and give the original back when they disagree.
"""

from __future__ import annotations

import copy
import warnings
from typing import Any

import torch
from torch import nn
from torch.nn.utils.fusion import fuse_conv_bn_eval

_CONVOLUTIONS = (nn.Conv2d, nn.ConvTranspose2d)

#: timm block class name -> (convolution, BatchNorm) attribute pairs, in forward order
TIMM_PAIRS: dict[str, tuple[tuple[str, str], ...]] = {
    "EfficientNetFeatures": (("conv_stem", "bn1"),),
    "EfficientNet": (("conv_stem", "bn1"), ("conv_head", "bn2")),
    "MobileNetV3Features": (("conv_stem", "bn1"),),
    "InvertedResidual": (("conv_s2d", "bn_s2d"), ("conv_pw", "bn1"), ("conv_dw", "bn2"), ("conv_pwl", "bn3")),
    "DepthwiseSeparableConv": (("conv_s2d", "bn_s2d"), ("conv_dw", "bn1"), ("conv_pw", "bn2")),
    "EdgeResidual": (("conv_exp", "bn1"), ("conv_pwl", "bn2")),
    "ConvBnAct": (("conv", "bn1"),),
    "ConvNormAct": (("conv", "bn"),),
    "BasicBlock": (("conv1", "bn1"), ("conv2", "bn2")),
    "Bottleneck": (("conv1", "bn1"), ("conv2", "bn2"), ("conv3", "bn3")),
    "ResNet": (("conv1", "bn1"),),
}


def fold_batch_norms(module: nn.Module, example_input: torch.Tensor | None = None,
                     atol: float = 1e-4) -> nn.Module:
    """An eval-mode copy of ``module`` with every foldable BatchNorm2d merged into the
    convolution before it: in an nn.Sequential, or in a timm block of ``TIMM_PAIRS``. A
    plain BatchNorm becomes nn.Identity; timm's BatchNormAct2d keeps its dropout and
    activation. The module itself is left as it is. Only for inference: the folded copy has
    no running statistics to update.

    ``example_input``: when given and anything was folded, both run on it; if any output
    differs by more than ``atol`` (a timm version whose block forward is not the one
    ``TIMM_PAIRS`` describes), a warning names the module and an unfolded eval copy is
    returned."""
    folded = copy.deepcopy(module).eval()
    count = 0
    for parent in folded.modules():
        if isinstance(parent, nn.Sequential):
            for i in range(len(parent) - 1):
                if _foldable(parent[i], parent[i + 1]):
                    parent[i], parent[i + 1] = _fold(parent[i], parent[i + 1])
                    count += 1
        for conv_name, norm_name in TIMM_PAIRS.get(type(parent).__name__, ()):
            convolution, norm = getattr(parent, conv_name, None), getattr(parent, norm_name, None)
            if _foldable(convolution, norm):
                fused, remainder = _fold(convolution, norm)
                setattr(parent, conv_name, fused)
                setattr(parent, norm_name, remainder)
                count += 1
    if count == 0 or example_input is None:
        return folded
    was_training = module.training
    with torch.no_grad():
        reference, result = module.eval()(example_input), folded(example_input)
    module.train(was_training)   # the caller's module keeps its mode
    worst = max((float((a.float() - b.float()).abs().max()) for a, b in zip(_tensors(reference), _tensors(result))),
                default=0.0)
    if worst > atol:
        warnings.warn(f"folding {count} BatchNorms of {type(module).__name__} changed its output by {worst:.2e}; "
                      "running it unfolded", stacklevel=2)
        return copy.deepcopy(module).eval()
    return folded


def _foldable(convolution: Any, norm: Any) -> bool:
    return (isinstance(convolution, _CONVOLUTIONS) and isinstance(norm, nn.BatchNorm2d)
            and norm.track_running_stats and norm.running_mean is not None)


def _fold(convolution: nn.Module, norm: nn.BatchNorm2d) -> tuple[nn.Module, nn.Module]:
    """(the convolution with the BatchNorm merged in, what is left of the BatchNorm)."""
    fused = fuse_conv_bn_eval(convolution, norm, transpose=isinstance(convolution, nn.ConvTranspose2d))
    rest = [getattr(norm, name) for name in ("drop", "act")   # timm's BatchNormAct2d: bn -> drop -> act
            if not isinstance(getattr(norm, name, nn.Identity()), nn.Identity)]
    return fused, (nn.Sequential(*rest) if rest else nn.Identity())


def _tensors(value: Any) -> list[torch.Tensor]:
    if isinstance(value, torch.Tensor):
        return [value]
    if isinstance(value, dict):
        return [t for key in sorted(value) for t in _tensors(value[key])]
    if isinstance(value, (list, tuple)):
        return [t for item in value for t in _tensors(item)]
    return []
