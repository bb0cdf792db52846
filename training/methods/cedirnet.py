"""CeDiRNet-3DoF as a method: DenseRegNet, the direction/orientation targets and their
uncertainty-weighted L1 loss, and decoding through a frozen localizer (LocNet or voting)
and the paper's peak detection (REFERENCE.md section 3)."""

from __future__ import annotations

from typing import Any

import torch
from torch import nn

from training.data.transforms import pad_to_multiple, unpad
from training.methods.base import Decoded, Method, TargetBuilder, as_decoded
from training.targets import make_targets

#: Peak-detection settings of the paper (REFERENCE.md section 3).
DEFAULT_PEAKS: dict[str, Any] = {"window": 11, "border": 5, "blur_sigma": 1.0}


def run_network(model: nn.Module, localizer: nn.Module, image: torch.Tensor,
                channels_last: bool = True) -> tuple[dict[str, torch.Tensor], torch.Tensor]:
    """(B, C, H, W) input of any H, W -> (DenseRegNet outputs, heatmap (B, 1, H, W)).

    The input is padded to a multiple of the network stride, the model and the localizer
    run on the padded frame, and every output is cropped back to (H, W). This is exactly
    what the exported ONNX graph computes when given the padded input, so the torch and
    ONNX backends agree on every frame size."""
    height, width = image.shape[-2:]
    padded = pad_to_multiple(image)
    if channels_last:
        padded = padded.contiguous(memory_format=torch.channels_last)
    outputs = model(padded)
    heatmap = localizer(outputs["direction"].float())   # NHWC like the input, LocNet's fastest layout here
    return {k: unpad(v, (height, width)) for k, v in outputs.items()}, unpad(heatmap, (height, width))


def decode_outputs(outputs: dict[str, torch.Tensor], heatmap: torch.Tensor, threshold: float,
                   peak_options: dict[str, Any] | None = None
                   ) -> list[Decoded]:
    """Per image of a batch: (points (K, 2), scores (K,), angles (K,) or None) in NETWORK pixels.

    ``heatmap`` (B, 1, H, W); ``outputs["orientation"]`` (B, 2, H, W) when predicted."""
    from training.localization import detect_peaks, read_angles

    options = {**DEFAULT_PEAKS, **(peak_options or {})}
    peaks = detect_peaks(heatmap.float(), threshold, **options)
    angles_list: list[Any] = [None] * len(peaks)
    if "orientation" in outputs:
        angles_list = read_angles(outputs["orientation"].float(), [torch.as_tensor(p) for p, _ in peaks])
    return [as_decoded(torch.as_tensor(points), torch.as_tensor(scores),
                       None if angles is None else torch.as_tensor(angles))
            for (points, scores), angles in zip(peaks, angles_list)]


def field_image(field: torch.Tensor) -> torch.Tensor:
    """(2, H, W) unit-vector field -> (3, H, W) colour image in [0, 1] for TensorBoard:
    red = x component, green = y component, blue constant."""
    x, y = field[0].float(), field[1].float()
    return torch.stack([(x + 1) / 2, (y + 1) / 2, torch.full_like(x, 0.5)]).clamp(0, 1)


class CeDiRNetMethod(Method):
    """The paper's method; ``localizer`` maps direction (B, 3, H, W) -> heatmap (B, 1, H, W)
    and stays frozen (LocNet is trained separately, on synthetic fields only).

    Args:
        localizer: the frozen localizer module (conf/localizer/*.yaml).
        peak_options: overrides of the paper's peak settings (window 11, border 5, blur 1).
    """

    name = "cedirnet"

    def __init__(self, localizer: nn.Module, peak_options: dict[str, Any] | None = None) -> None:
        self.localizer = localizer.eval()
        for parameter in self.localizer.parameters():
            parameter.requires_grad_(False)
        self.peak_options = dict(peak_options or {})

    def target_builder(self) -> TargetBuilder:
        return make_targets

    def to(self, device: torch.device | str) -> CeDiRNetMethod:
        self.localizer = self.localizer.to(device)
        return self

    def detect(self, model: nn.Module, image: torch.Tensor, threshold: float) -> list[Decoded]:
        outputs, heatmap = run_network(model, self.localizer, image)
        return decode_outputs(outputs, heatmap, threshold, self.peak_options)

    def log_images(self, writer: Any, batch: dict[str, Any], outputs: dict[str, torch.Tensor], step: int) -> None:
        predicted = outputs["direction"][0, :2].detach().float().cpu()
        true = batch["targets"]["direction"][0, :2].float()
        writer.add_image("fields/direction_predicted", field_image(predicted), step)
        writer.add_image("fields/direction_true", field_image(true), step)
        if "orientation" in outputs and "orientation" in batch["targets"]:
            writer.add_image("fields/orientation_predicted",
                             field_image(outputs["orientation"][0].detach().float().cpu()), step)
            writer.add_image("fields/orientation_true", field_image(batch["targets"]["orientation"][0].float()), step)
        heatmap = self.localizer(outputs["direction"][:1].detach().float())[0]
        writer.add_image("fields/heatmap", (heatmap / heatmap.max().clamp(min=1e-6)).cpu(), step)
        super().log_images(writer, batch, outputs, step)
