"""LocNet: the localization network of CeDiRNet (Tabernik et al.), direction field -> heatmap.

It looks only at the 2 unit-vector channels of a direction field, never at the image, so it
is domain agnostic: it is trained once on synthetic fields (training.localization.locnet_data) and then
frozen while DenseRegNet trains. Architecture (REFERENCE.md section 3): four stride-2
Conv3x3+BN+ReLU down to 1/16, four parallel dilated Conv3x3 (dilations 1, 4, 8, 12)
concatenated, four stride-2 ConvTranspose5x5+BN+ReLU back up, Conv3x3 to one channel.
About 0.2 M parameters.

``output_stride=2`` makes the lite variant (assets/locnet_lite_v1.pt, with narrower widths
and ``unit_input``): the decoder stops at half resolution and the one-channel logits are
interpolated back up. At full resolution the last
ConvTranspose and the output Conv3x3 cost over half of LocNet's time on a CPU (16 channels
at every pixel, memory-bound), while a corner's 5-pixel target blob is still resolved at
half resolution. Measured in docs/model.md ("Localizers").
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from training.localization.unit_directions import unit_vectors

#: Total downsampling of LocNet; inputs are padded to a multiple of it.
LOCNET_STRIDE = 16
#: Strides LocNet's decoder may stop at (the logits are interpolated from there).
OUTPUT_STRIDES = (1, 2, 4)


def _conv_bn_relu(in_channels: int, out_channels: int, dilation: int = 1, stride: int = 1) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(in_channels, out_channels, 3, stride=stride, padding=dilation, dilation=dilation, bias=False),
        nn.BatchNorm2d(out_channels),
        nn.ReLU(inplace=True),
    )


def upsample_logits(logits: torch.Tensor, factor: int) -> torch.Tensor:
    """(B, 1, h, w) logits at stride ``factor`` -> (B, 1, factor*h, factor*w).

    LocNet's strided convolutions put low-resolution pixel j at full-resolution pixel
    factor*j (padding keeps kernel centres on the input grid), so the interpolation maps
    output pixel i to input i / factor exactly (align_corners on a (factor*(h-1)+1)-long
    grid) and repeats the last row and column for the remaining factor - 1 pixels; the
    usual half-pixel convention would shift every corner by (factor - 1) / 2 pixels."""
    height, width = logits.shape[-2:]
    # replicating one low-resolution row and column first is the same and a factor**2 cheaper:
    # output pixels past factor*(h-1) fall between the last pixel and its copy
    padded = F.pad(logits, (0, 1, 0, 1), mode="replicate")
    grid = (factor * height + 1, factor * width + 1)
    upsampled = F.interpolate(padded, size=grid, mode="bilinear", align_corners=True)
    return upsampled[..., : factor * height, : factor * width]


def _deconv_bn_relu(in_channels: int, out_channels: int) -> nn.Sequential:
    return nn.Sequential(
        nn.ConvTranspose2d(in_channels, out_channels, 5, stride=2, padding=2, output_padding=1, bias=False),
        nn.BatchNorm2d(out_channels),
        nn.ReLU(inplace=True),
    )


class LocNet(nn.Module):
    """Direction field (B, 2 or 3, H, W) -> corner heatmap logits (B, 1, H, W).

    Only channels 0 and 1 (x- and y-component of the unit vector to the nearest corner)
    are used; a third log-distance channel, if present, is ignored, so the full DenseRegNet
    ``direction`` output can be passed as is. Any H, W works (padded to a multiple of 16
    with zeros, i.e. "no field", then cropped).

    ``output_stride`` 1 (the paper's), 2 or 4: the decoder has 4 - log2(output_stride)
    stages (one width each in ``decoder_channels``) and the logits are interpolated from
    that stride (:func:`upsample_logits`).

    ``unit_input``: scale every vector to unit length first, in training and in use.
    DenseRegNet's vectors are shorter than one where it is unsure (median length 0.76 on the
    demo's test set), while the training fields are unit vectors plus noise. The lite LocNet trained
    without it learned to trust the length: on DenseRegNet's fields its heatmap at labelled
    corners had a median of 0.004, against 0.16 for locnet_v1. The direction alone carries
    the sink.
    """

    def __init__(self, in_channels: int = 2, encoder_channels: tuple[int, ...] = (16, 16, 32, 32),
                 dilations: tuple[int, ...] = (1, 4, 8, 12), dilated_channels: int = 32,
                 decoder_channels: tuple[int, ...] = (32, 32, 16, 16), output_stride: int = 1,
                 unit_input: bool = False) -> None:
        super().__init__()
        if output_stride not in OUTPUT_STRIDES:
            raise ValueError(f"LocNet output_stride must be one of {list(OUTPUT_STRIDES)}, got {output_stride}")
        stages = 4 - OUTPUT_STRIDES.index(output_stride)
        if len(encoder_channels) != 4 or len(decoder_channels) != stages:
            raise ValueError(f"LocNet needs 4 encoder widths (stride 16) and {stages} decoder widths (back up to "
                             f"output_stride {output_stride}), got {len(encoder_channels)} and {len(decoder_channels)}")
        self.in_channels = in_channels
        self.output_stride = output_stride
        self.unit_input = bool(unit_input)
        widths = [in_channels, *encoder_channels]
        self.encoder = nn.Sequential(*(_conv_bn_relu(widths[i], widths[i + 1], stride=2) for i in range(4)))
        self.context = nn.ModuleList(_conv_bn_relu(encoder_channels[-1], dilated_channels, dilation=d)
                                     for d in dilations)
        widths = [dilated_channels * len(dilations), *decoder_channels]
        self.decoder = nn.Sequential(*(_deconv_bn_relu(widths[i], widths[i + 1]) for i in range(stages)))
        self.output = nn.Conv2d(decoder_channels[-1], 1, 3, padding=1)

    def config(self) -> dict:
        """Constructor arguments, stored in checkpoints."""
        return {
            "in_channels": self.in_channels,
            "encoder_channels": [block[0].out_channels for block in self.encoder],
            "dilations": [branch[0].dilation[0] for branch in self.context],
            "dilated_channels": self.context[0][0].out_channels,
            "decoder_channels": [block[0].out_channels for block in self.decoder],
            "output_stride": self.output_stride,
            "unit_input": self.unit_input,
        }

    def forward(self, direction: torch.Tensor) -> torch.Tensor:
        if direction.dim() != 4 or direction.shape[1] < self.in_channels:
            raise ValueError(f"LocNet expects a direction field (B, >={self.in_channels}, H, W), "
                             f"got {tuple(direction.shape)}")
        x = direction[:, : self.in_channels]
        if self.unit_input:
            x = unit_vectors(x)
        height, width = x.shape[-2:]
        pad_h = (-height) % LOCNET_STRIDE
        pad_w = (-width) % LOCNET_STRIDE
        if pad_h or pad_w:
            x = F.pad(x, (0, pad_w, 0, pad_h))
        # NHWC: 33 against 56 ms at 480x256 on one CPU thread (the copy of 2 channels costs ~0.2)
        x = self.encoder(x.contiguous(memory_format=torch.channels_last))
        x = torch.cat([branch(x) for branch in self.context], dim=1)
        x = self.output(self.decoder(x))
        if self.output_stride > 1:
            x = upsample_logits(x, self.output_stride)
        return x[..., :height, :width]
