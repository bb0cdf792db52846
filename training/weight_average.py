"""An exponential moving average of a model's weights, the copy a run deploys.

A short CPU run ends on the weights of its last few small-batch steps, which wander around
the minimum the schedule was heading for; their running average sits nearer its centre.
The average warms up (its decay starts near zero and grows towards ``decay``), so that a run
of a few hundred steps is not averaged towards its random start, and it covers the floating
buffers as well (BatchNorm's running statistics), so that the averaged weights are scored
with statistics that belong to them.

The average is a module of its own (a copy of the model), so validation scores it directly
and a checkpoint's weights load into it with the same checks as into the model.
"""

from __future__ import annotations

import copy
from typing import Any

import torch
from torch import nn


class WeightAverage:
    """An EMA of ``model``'s parameters and floating buffers, updated after every step.

    Args:
        model: the module whose weights are averaged; ``module`` starts as a copy of it.
        decay: the decay the warm-up reaches; the effective decay at update ``n`` is
            ``min(decay, (1 + n) / (warmup + n))``.
        warmup: how quickly the decay grows: 10 averages the last ~half of a 20-step run and
            reaches 0.999 after ~9,000 updates.
    """

    def __init__(self, model: nn.Module, decay: float = 0.999, warmup: float = 10.0) -> None:
        if not 0.0 < decay < 1.0:
            raise ValueError(f"trainer.ema_decay must lie in (0, 1), got {decay}")
        if warmup < 1.0:
            raise ValueError(f"the weight average's warm-up must be at least 1, got {warmup}")
        self.decay, self.warmup = float(decay), float(warmup)
        self.updates = 0
        self.module = copy.deepcopy(model).eval().requires_grad_(False)
        # state_dict tensors share storage with the modules' own, so these pairs stay live
        # across optimiser steps and checkpoint loads (both write in place)
        averaged, trained = self.module.state_dict(), model.state_dict()
        self._floats = ([averaged[k] for k, v in averaged.items() if v.is_floating_point()],
                        [trained[k] for k, v in averaged.items() if v.is_floating_point()])
        self._integers = [(averaged[k], trained[k]) for k, v in averaged.items() if not v.is_floating_point()]

    def current_decay(self) -> float:
        return min(self.decay, (1.0 + self.updates) / (self.warmup + self.updates))

    @torch.no_grad()
    def update(self) -> None:
        """Move the average towards the model's weights now (integer buffers are copied)."""
        torch._foreach_lerp_(self._floats[0], self._floats[1], 1.0 - self.current_decay())
        for averaged, trained in self._integers:
            averaged.copy_(trained)
        self.updates += 1

    def weights(self) -> dict[str, torch.Tensor]:
        """The averaged state_dict (loads into the model it was made from)."""
        return self.module.state_dict()

    def state_dict(self) -> dict[str, Any]:
        return {"decay": self.decay, "warmup": self.warmup, "updates": self.updates}
