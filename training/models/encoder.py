"""timm encoders for DenseRegNet: creation, stride selection, RGB-D stem and offline weights.

CeDiRNet-3DoF (Tabernik et al., "Center Direction Network for Grasping Point Localization
on Cloths") uses a 4-stage encoder with strides 4/8/16/32. We take any timm backbone with
``features_only=True`` and keep exactly the feature maps at those strides, so the decoder
can be sized from ``feature_info`` instead of hard-coded widths.

RGB-D is early fusion: depth is a 4th input channel. Pretrained weights are 3-channel,
and the extra stem input channel must start at zero so that at step 0 the network
computes exactly what the ImageNet network computes on RGB (timm's own ``in_chans``
adaptation repeats/rescales the RGB filters instead, which is why we do it here).
"""

from __future__ import annotations

from pathlib import Path

import torch
from torch import nn

from dataset_contract.offline_weights import OfflineWeightsError
from dataset_contract.offline_weights import offline_weights_path as _offline_weights_path

#: Strides of the four feature maps the FPN decoder consumes.
ENCODER_STRIDES: tuple[int, ...] = (4, 8, 16, 32)

#: Encoders that have an offline ImageNet checkpoint (``pretrained="offline"``; dataset_contract.offline_weights).
OFFLINE_ENCODERS: tuple[str, ...] = ("mobilenetv2_100",)


class ModelConfigError(ValueError):
    """A model configuration that cannot be built (unknown encoder, bad channel count ...)."""


def create_encoder(name: str, in_channels: int, pretrained: bool | str) -> tuple[nn.Module, list[int], list[int]]:
    """Build a timm ``features_only`` encoder and pick its stride-4/8/16/32 outputs.

    Returns ``(encoder, positions, channels)``: ``encoder(x)`` returns a list of feature
    maps, ``positions`` are the indices in that list at strides (4, 8, 16, 32) and
    ``channels`` their widths.

    ``pretrained``: False (random init), True (timm hub download, online users) or
    "offline" (torchvision's MobileNetV2 ImageNet file, dataset_contract.offline_weights).
    """
    import timm  # deferred: importing timm costs ~1 s and is not needed for LocNet-only users

    if not isinstance(in_channels, int) or in_channels < 1:
        raise ModelConfigError(f"model.in_channels must be a positive integer (3 = RGB, 4 = RGB-D), "
                               f"got {in_channels!r}")
    if not timm.is_model(name):
        raise ModelConfigError(
            f"model.encoder={name!r} is not a timm model name; tested encoders: "
            f"{sorted({v['encoder'] for v in ENCODER_VARIANTS.values()})}"
        )
    if pretrained not in (False, True, "offline"):
        raise ModelConfigError(f"model.pretrained must be false, true or 'offline', got {pretrained!r}")
    if pretrained == "offline" and name not in OFFLINE_ENCODERS:
        raise ModelConfigError(
            f"model.pretrained='offline' exists only for encoders {list(OFFLINE_ENCODERS)}, not {name!r}; "
            "use pretrained=true (downloads timm weights) or pretrained=false"
        )
    if pretrained and in_channels < 3:
        raise ModelConfigError(f"pretrained ImageNet weights need in_channels >= 3, got {in_channels}")

    use_hub = pretrained is True
    encoder = timm.create_model(name, features_only=True, pretrained=use_hub, in_chans=3 if pretrained else in_channels)
    if pretrained == "offline":
        load_offline_mobilenet_v2(encoder)
    if pretrained and in_channels != 3:
        extend_stem_with_zero_channels(encoder, in_channels)

    reductions = list(encoder.feature_info.reduction())
    widths = list(encoder.feature_info.channels())
    positions = []
    for stride in ENCODER_STRIDES:
        matches = [i for i, r in enumerate(reductions) if r == stride]
        if not matches:
            raise ModelConfigError(
                f"model.encoder={name!r} has feature strides {reductions}; DenseRegNet needs {list(ENCODER_STRIDES)}"
            )
        positions.append(matches[-1])  # deepest map at that stride
    return encoder, positions, [widths[i] for i in positions]


def _first_conv(module: nn.Module) -> tuple[nn.Module, str, nn.Conv2d]:
    """The first Conv2d in definition order (the stem), with its parent and attribute name."""
    for name, child in module.named_modules():
        if isinstance(child, nn.Conv2d):
            parent_name, _, attr = name.rpartition(".")
            return module.get_submodule(parent_name) if parent_name else module, attr, child
    raise ModelConfigError(f"no Conv2d stem found in {type(module).__name__}")


def extend_stem_with_zero_channels(encoder: nn.Module, in_channels: int) -> None:
    """Replace the 3-channel stem conv by an ``in_channels`` one whose extra inputs are zero.

    The RGB filters are copied unchanged, so with pretrained weights the RGB-D network
    initially ignores depth and behaves exactly like the RGB network.
    """
    parent, attr, conv = _first_conv(encoder)
    if conv.in_channels != 3:
        raise ModelConfigError(f"expected a 3-channel stem to extend, found {conv.in_channels} input channels")
    new = nn.Conv2d(
        in_channels, conv.out_channels, conv.kernel_size, stride=conv.stride, padding=conv.padding,
        dilation=conv.dilation, groups=conv.groups, bias=conv.bias is not None, padding_mode=conv.padding_mode,
    )
    with torch.no_grad():
        new.weight.zero_()
        new.weight[:, :3] = conv.weight
        if conv.bias is not None:
            new.bias.copy_(conv.bias)
    # timm "same"-padding convs (Conv2dSame) are subclasses of Conv2d with a custom forward;
    # keep the class so their padding behaviour survives.
    if type(conv) is not nn.Conv2d:
        new.__class__ = type(conv)
    setattr(parent, attr, new)


def offline_weights_path() -> Path:
    """Path of torchvision's MobileNetV2 ImageNet file (dataset_contract.offline_weights, sha256-checked)."""
    try:
        return _offline_weights_path()
    except OfflineWeightsError as error:
        raise ModelConfigError(f"pretrained='offline': {error}") from None


def load_offline_mobilenet_v2(encoder: nn.Module) -> None:
    """Copy torchvision's ``mobilenet_v2`` ImageNet weights into timm's ``mobilenetv2_100`` encoder.

    The two implementations list their tensors in the same order with the same shapes
    (stem, 17 inverted-residual blocks, each conv followed by its BatchNorm), so the
    mapping is positional. The features-only encoder stops at the last block, so the
    torchvision tail (``features.18`` = 1x1 head conv, ``classifier``) must be exactly
    what is left over; anything else means the layouts disagree and we refuse.
    """
    source = torch.load(offline_weights_path(), map_location="cpu", weights_only=True)
    target = encoder.state_dict()
    source_items = list(source.items())
    target_keys = list(target.keys())
    if len(source_items) < len(target_keys):
        raise ModelConfigError("offline MobileNetV2 checkpoint has fewer tensors than the timm encoder")
    mapped = {}
    for key, (source_key, value) in zip(target_keys, source_items[: len(target_keys)]):
        if tuple(value.shape) != tuple(target[key].shape):
            raise ModelConfigError(f"offline weights: {source_key} {tuple(value.shape)} does not fit "
                                   f"{key} {tuple(target[key].shape)}")
        mapped[key] = value
    leftover = [k for k, _ in source_items[len(target_keys):]]
    if not all(k.startswith(("features.18.", "classifier.")) for k in leftover):
        raise ModelConfigError(f"offline weights: unexpected unmapped tensors {leftover[:4]}")
    encoder.load_state_dict(mapped, strict=True)


# ----------------------------------------------------------------------------- variants (plain data)

#: Encoders we test and ship configs for, with their paper-scale decoder widths.
#: Tested variants, keyed like their conf/model/<key>.yaml (the value's ``encoder`` is timm's name).
ENCODER_VARIANTS: dict[str, dict] = {
    "convnext_base": dict(encoder="convnext_base", pyramid_channels=256, segmentation_channels=128),
    "convnext_large": dict(encoder="convnext_large", pyramid_channels=256, segmentation_channels=128),
    "convnext_tiny": dict(encoder="convnext_tiny", pyramid_channels=256, segmentation_channels=128),
    "resnet101": dict(encoder="resnet101", pyramid_channels=256, segmentation_channels=128),
    # CPU default: small, and has offline ImageNet weights; a decoder of 64/32 (128/64 until 25 Dec)
    # makes a CPU step 1.4-1.5x cheaper (conf/model/mobilenetv2.yaml, docs/model.md "Decoder width").
    "mobilenetv2": dict(encoder="mobilenetv2_100", pyramid_channels=64, segmentation_channels=32,
                        pretrained="offline"),
    # Unit tests: timm's 0.2 M-parameter test ConvNeXt, same code path as the paper model.
    "tiny": dict(encoder="test_convnext", pyramid_channels=32, segmentation_channels=32),
}
