"""LocNet: the localization network of CeDiRNet (Tabernik et al.), direction field -> heatmap.

It looks only at the 2 unit-vector channels of a direction field, never at the image, so it
is domain agnostic: it is trained once on synthetic fields (training.localization.locnet_data) and then
frozen while DenseRegNet trains. Architecture (REFERENCE.md section 3): four stride-2
Conv3x3+BN+ReLU down to 1/16, four parallel dilated Conv3x3 (dilations 1, 4, 8, 12)
concatenated, four stride-2 ConvTranspose5x5+BN+ReLU back up, Conv3x3 to one channel.
About 0.2 M parameters.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

#: Total downsampling of LocNet; inputs are padded to a multiple of it.
LOCNET_STRIDE = 16


def _conv_bn_relu(in_channels: int, out_channels: int, dilation: int = 1, stride: int = 1) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(in_channels, out_channels, 3, stride=stride, padding=dilation, dilation=dilation, bias=False),
        nn.BatchNorm2d(out_channels),
        nn.ReLU(inplace=True),
    )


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
    """

    def __init__(self, in_channels: int = 2, encoder_channels: tuple[int, ...] = (16, 16, 32, 32),
                 dilations: tuple[int, ...] = (1, 4, 8, 12), dilated_channels: int = 32,
                 decoder_channels: tuple[int, ...] = (32, 32, 16, 16)) -> None:
        super().__init__()
        if len(encoder_channels) != 4 or len(decoder_channels) != 4:
            raise ValueError("LocNet needs 4 encoder and 4 decoder widths (stride 16 down and back up)")
        self.in_channels = in_channels
        widths = [in_channels, *encoder_channels]
        self.encoder = nn.Sequential(*(_conv_bn_relu(widths[i], widths[i + 1], stride=2) for i in range(4)))
        self.context = nn.ModuleList(_conv_bn_relu(encoder_channels[-1], dilated_channels, dilation=d)
                                     for d in dilations)
        widths = [dilated_channels * len(dilations), *decoder_channels]
        self.decoder = nn.Sequential(*(_deconv_bn_relu(widths[i], widths[i + 1]) for i in range(4)))
        self.output = nn.Conv2d(decoder_channels[-1], 1, 3, padding=1)

    def config(self) -> dict:
        """Constructor arguments, stored in checkpoints."""
        return {
            "in_channels": self.in_channels,
            "encoder_channels": [block[0].out_channels for block in self.encoder],
            "dilations": [branch[0].dilation[0] for branch in self.context],
            "dilated_channels": self.context[0][0].out_channels,
            "decoder_channels": [block[0].out_channels for block in self.decoder],
        }

    def forward(self, direction: torch.Tensor) -> torch.Tensor:
        if direction.dim() != 4 or direction.shape[1] < self.in_channels:
            raise ValueError(f"LocNet expects a direction field (B, >={self.in_channels}, H, W), "
                             f"got {tuple(direction.shape)}")
        x = direction[:, : self.in_channels]
        height, width = x.shape[-2:]
        pad_h = (-height) % LOCNET_STRIDE
        pad_w = (-width) % LOCNET_STRIDE
        if pad_h or pad_w:
            x = F.pad(x, (0, pad_w, 0, pad_h))
        x = self.encoder(x)
        x = torch.cat([branch(x) for branch in self.context], dim=1)
        x = self.output(self.decoder(x))
        return x[..., :height, :width]
