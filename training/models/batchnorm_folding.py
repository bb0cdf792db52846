"""Fold inference-time BatchNorm into the convolution before it.

A frozen network's BatchNorm is an affine map per channel, so it can be merged into the
weights and bias of the convolution that feeds it. For LocNet, which runs on the full
direction field of every frame, its twelve BatchNorms were about a quarter of its CPU time
(24 Dec 2026, 480x256, one thread, the field in channels_last as DenseRegNet returns it):
folded, LocNet with the distance gate took 17.7 ms instead of 24.6 (timed in one process,
interleaved). The outputs agree to float rounding (about 1e-6).
"""

from __future__ import annotations

import copy

from torch import nn
from torch.nn.utils.fusion import fuse_conv_bn_eval

_CONVOLUTIONS = (nn.Conv2d, nn.ConvTranspose2d)


def fold_batch_norms(module: nn.Module) -> nn.Module:
    """An eval-mode copy of ``module`` in which every BatchNorm2d that directly follows a
    Conv2d or ConvTranspose2d inside an nn.Sequential is merged into it (and replaced by
    nn.Identity). The module itself is left as it is; any other layer is copied unchanged.
    Only for inference: the folded copy has no running statistics to update."""
    folded = copy.deepcopy(module).eval()
    for sequence in folded.modules():
        if not isinstance(sequence, nn.Sequential):
            continue
        for i in range(len(sequence) - 1):
            convolution, norm = sequence[i], sequence[i + 1]
            if isinstance(convolution, _CONVOLUTIONS) and isinstance(norm, nn.BatchNorm2d) and norm.track_running_stats:
                transposed = isinstance(convolution, nn.ConvTranspose2d)
                sequence[i] = fuse_conv_bn_eval(convolution, norm, transpose=transposed)
                sequence[i + 1] = nn.Identity()
    return folded
