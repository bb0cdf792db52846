"""Localizers (direction field -> heatmap), peak detection and angle read-out."""

from __future__ import annotations

from pathlib import Path

import torch
from torch import nn

from dataset_contract.resources import asset_path
from training.localization.distance_gate import DistanceGate
from training.localization.locnet import LOCNET_STRIDE, LocNet
from training.localization.peaks import blur, detect_peaks, peak_map, read_angles
from training.localization.unit_directions import UnitDirections
from training.localization.voting import VotingLocalizer

#: The LocNet checkpoint shipped with the package (assets/locnet_v1.pt).
DEFAULT_LOCNET_CHECKPOINT = asset_path("locnet_v1.pt")
#: The lite LocNet shipped with the package (conf/locnet_lite.yaml; decoder stops at stride 2).
DEFAULT_LOCNET_LITE_CHECKPOINT = asset_path("locnet_lite_v1.pt")
LOCNET_CHECKPOINT_FORMAT = "towelgrasp.locnet/1"
#: kind -> the shipped checkpoint it loads when none is given
SHIPPED_LOCNETS = {"locnet": DEFAULT_LOCNET_CHECKPOINT, "locnet_lite": DEFAULT_LOCNET_LITE_CHECKPOINT}
LOCALIZER_KINDS = (*SHIPPED_LOCNETS, "voting")


def load_locnet(checkpoint: str | Path) -> LocNet:
    """LocNet from a checkpoint written by training.localization.locnet_train (loads with weights_only=True)."""
    path = Path(checkpoint)
    if not path.is_file():
        raise FileNotFoundError(f"LocNet checkpoint {path} does not exist; train one with `make train-locnet` "
                                "or use localizer kind 'voting'")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as error:  # corrupt file, or pickled objects other than tensors/containers
        raise ValueError(f"cannot read LocNet checkpoint {path}: {error}") from error
    if not isinstance(payload, dict) or payload.get("format") != LOCNET_CHECKPOINT_FORMAT:
        raise ValueError(f"{path} is not a LocNet checkpoint (expected format {LOCNET_CHECKPOINT_FORMAT!r})")
    model = LocNet(**payload["config"])
    try:
        model.load_state_dict(payload["state_dict"])
    except RuntimeError as error:
        raise ValueError(f"LocNet checkpoint {path} does not match its stored config: {error}") from error
    return model


def build_localizer(kind: str = "locnet", checkpoint: str | None = None, voting_radius: int = 12,
                    distance_gate: float = 0.0, gate_free_px: float = 2.0, gate_window: int = 9,
                    unit_directions: bool = False) -> nn.Module:
    """A frozen localizer mapping a direction field (B, 2 or 3, H, W) to a heatmap (B, 1, H, W).

    Args:
        kind: "locnet" (learned; loads ``checkpoint`` or the shipped assets/locnet_v1.pt),
            "locnet_lite" (the same, shipped assets/locnet_lite_v1.pt: about 2.2x faster on
            a CPU, docs/model.md "Localizers") or "voting" (training-free, see
            training.localization.voting).
        checkpoint: LocNet checkpoint path; None means the shipped one.
        voting_radius: vote radius in pixels for kind "voting".
        distance_gate: > 0 wraps the localizer in a DistanceGate of this strength (it then
            needs the 3-channel direction, whose log-distance channel scales the heatmap;
            training.localization.distance_gate); 0 leaves the heatmap as the paper's.
        gate_free_px, gate_window: the gate's distance without penalty and neighbourhood.
        unit_directions: rescale the direction vectors to length 1 before the localizer
            reads them (training.localization.unit_directions); False feeds them as
            predicted, as the paper does.

    Returns:
        A module in eval mode with requires_grad False (LocNet stays frozen while
        DenseRegNet trains, as in the paper). Heatmap scales differ: LocNet's peaks are
        about 1, voting's at most 1; pick the peak threshold per kind.
    """
    if kind in SHIPPED_LOCNETS:
        model: nn.Module = load_locnet(checkpoint if checkpoint is not None else SHIPPED_LOCNETS[kind])
    elif kind == "voting":
        if checkpoint is not None:
            raise ValueError("localizer kind 'voting' takes no checkpoint")
        model = VotingLocalizer(radius=voting_radius)
    else:
        raise ValueError(f"localizer.kind={kind!r} is unknown; choose one of {list(LOCALIZER_KINDS)}")
    if unit_directions:
        model = UnitDirections(model)
    if distance_gate < 0:
        raise ValueError(f"localizer.distance_gate must be >= 0 (0 = off), got {distance_gate}")
    if distance_gate > 0:
        model = DistanceGate(model, strength=distance_gate, free_px=gate_free_px, window=gate_window)
    model.eval()
    model.requires_grad_(False)
    return model


__all__ = [
    "DEFAULT_LOCNET_CHECKPOINT",
    "DEFAULT_LOCNET_LITE_CHECKPOINT",
    "DistanceGate",
    "LOCALIZER_KINDS",
    "LOCNET_STRIDE",
    "SHIPPED_LOCNETS",
    "UnitDirections",
    "LocNet",
    "VotingLocalizer",
    "blur",
    "build_localizer",
    "detect_peaks",
    "load_locnet",
    "peak_map",
    "read_angles",
]
