"""CeDiRNet-3DoF losses with learnable uncertainty weighting (see docs/model.md).

L_phi (direction): per-pixel weighted L1 over the three direction channels
(x-component, y-component, log10(R + 1)), with the weights of training.targets, which sum
to 1 per image; averaged over the batch. The log-distance channel is supervised exactly
like the two unit-vector channels (same weights), so the distance is learned where the
direction is.

L_theta (orientation): L1 over (sin, cos), averaged over the pixels inside the 30x30 boxes
of each image, then over the images that have at least one box (corner-free images carry
no orientation signal and do not dilute the others).

Total, with uncertainty weighting (Kendall et al. 2018):

    L = L_phi / (2 s_phi^2) + L_theta / (2 s_theta^2) + log(s_phi s_theta)

with log s_phi and log s_theta learnable ``nn.Parameter``s (initialised at 0, i.e. s = 1).
They are parameters of this module, so ``optimizer = Adam(list(model.parameters()) +
list(loss.parameters()))`` trains them (the reference implementation never did).
Without uncertainty weighting: L = L_phi + L_theta. Without angle regression: L = L_phi
and the uncertainty parameters are unused (one task has nothing to balance).

Hard background (``hard_background_gamma`` > 0; 0 is the paper's loss): the background's
half of the weight is spread over its pixels in proportion to (error / mean background
error) ** gamma (detached, capped at ``hard_background_cap`` times the mean) instead of
evenly. Why: a false corner (a fold's right angle, the corner of a book) is a few hundred
pixels whose directions converge and whose predicted distance is small, in a background of
~65,000 pixels; spread evenly, its share of L_phi is a fraction of a percent however wrong
it is, which is where the CPU-scale detectors' false detections come from (README, "Where
the errors are"). The background keeps its half, so the corner boxes are not starved.
"""

from __future__ import annotations

import torch
from torch import nn


class CeDiRNetLoss(nn.Module):
    """Direction + orientation L1 losses, optionally balanced by learned uncertainties."""

    def __init__(self, uncertainty_weighting: bool = True, predict_angle: bool = True,
                 hard_background_gamma: float = 0.0, hard_background_cap: float = 20.0) -> None:
        super().__init__()
        self.uncertainty_weighting = bool(uncertainty_weighting)
        self.predict_angle = bool(predict_angle)
        if not hard_background_gamma >= 0:
            raise ValueError(f"loss.hard_background_gamma must be >= 0, got {hard_background_gamma}")
        if not hard_background_cap >= 1:
            raise ValueError(f"loss.hard_background_cap must be >= 1, got {hard_background_cap}")
        self.hard_background_gamma = float(hard_background_gamma)
        self.hard_background_cap = float(hard_background_cap)
        if self.uncertainty_weighting and self.predict_angle:
            self.log_sigma_direction = nn.Parameter(torch.zeros(()))
            self.log_sigma_orientation = nn.Parameter(torch.zeros(()))
        else:
            self.register_parameter("log_sigma_direction", None)
            self.register_parameter("log_sigma_orientation", None)

    def forward(self, outputs: dict[str, torch.Tensor],
                targets: dict[str, torch.Tensor]) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """Total loss and its detached parts.

        Args:
            outputs: {"direction": (B, 3, H, W), "orientation": (B, 2, H, W)} from DenseRegNet.
            targets: batched training.targets fields: "direction" (B, 3, H, W),
                "direction_weight" (B, 1, H, W), "orientation" (B, 2, H, W),
                "orientation_mask" (B, 1, H, W).

        Returns:
            (total, parts) with parts "direction", "orientation", "sigma_direction",
            "sigma_orientation", "total" (scalars, detached).
        """
        needed = ("direction", "direction_weight") + (("orientation_mask",) if self.hard_background_gamma > 0 else ())
        for key in needed:
            if key not in targets:
                raise KeyError(f"CeDiRNetLoss needs targets[{key!r}]; got keys {sorted(targets)}")
        if "direction" not in outputs:
            raise KeyError(f"CeDiRNetLoss needs outputs['direction']; got keys {sorted(outputs)}")
        prediction = outputs["direction"].float()  # AMP outputs are reduced to float32 here
        if prediction.shape != targets["direction"].shape:
            raise ValueError(f"direction output {tuple(prediction.shape)} and target "
                             f"{tuple(targets['direction'].shape)} differ in shape")
        weight = targets["direction_weight"].to(prediction.dtype)
        error = (prediction - targets["direction"]).abs()
        if self.hard_background_gamma > 0:  # the boxes (orientation_mask) keep the paper's weights
            weight = self._focus_background(weight, error.detach().mean(dim=1, keepdim=True),
                                            targets["orientation_mask"].to(prediction.dtype))
        direction_loss = (error * weight).sum(dim=(1, 2, 3)).mean()

        zero = direction_loss.new_zeros(())
        if self.predict_angle:
            if "orientation" not in outputs:
                raise KeyError("CeDiRNetLoss(predict_angle=True) needs outputs['orientation']; build the model "
                               "with predict_angle=True or the loss with predict_angle=False")
            mask = targets["orientation_mask"].to(prediction.dtype)
            per_image = ((outputs["orientation"].float() - targets["orientation"]).abs() * mask).sum(dim=(1, 2, 3))
            box_pixels = mask.sum(dim=(1, 2, 3))
            has_boxes = box_pixels > 0
            per_image = per_image / box_pixels.clamp_min(1.0)
            orientation_loss = per_image.sum() / has_boxes.sum().clamp_min(1)
        else:
            orientation_loss = zero

        if self.log_sigma_direction is not None:
            total = (0.5 * torch.exp(-2.0 * self.log_sigma_direction) * direction_loss
                     + 0.5 * torch.exp(-2.0 * self.log_sigma_orientation) * orientation_loss
                     + self.log_sigma_direction + self.log_sigma_orientation)
            sigma_direction = self.log_sigma_direction.detach().exp()
            sigma_orientation = self.log_sigma_orientation.detach().exp()
        else:
            total = direction_loss + orientation_loss
            sigma_direction = sigma_orientation = torch.ones((), device=prediction.device)
        parts = {
            "total": total.detach(),
            "direction": direction_loss.detach(),
            "orientation": orientation_loss.detach(),
            "sigma_direction": sigma_direction,
            "sigma_orientation": sigma_orientation,
        }
        return total, parts

    def _focus_background(self, weight: torch.Tensor, error: torch.Tensor, boxes: torch.Tensor) -> torch.Tensor:
        """(B, 1, H, W) weights with each image's background share moved onto its hard pixels."""
        background = (boxes == 0) & (weight > 0)
        count = background.sum(dim=(1, 2, 3), keepdim=True).clamp_min(1)
        share = (weight * background).sum(dim=(1, 2, 3), keepdim=True)
        mean_error = (error * background).sum(dim=(1, 2, 3), keepdim=True) / count
        relative = (error / mean_error.clamp_min(1e-6)).clamp(1e-3, self.hard_background_cap)
        focus = relative.pow(self.hard_background_gamma) * background
        focus = focus / focus.sum(dim=(1, 2, 3), keepdim=True).clamp_min(1e-12)
        return torch.where(background, share * focus, weight)
