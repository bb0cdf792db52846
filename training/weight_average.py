"""An exponential moving average of a model's weights, the copy a run deploys.

A short CPU run ends on the weights of its last few small-batch steps, which wander around
the minimum the schedule was heading for; their running average sits nearer its centre.
The average warms up (its decay starts near zero and grows towards ``decay``), so that a run
of a few hundred steps is not averaged towards its random start, and it covers the floating
buffers as well (BatchNorm's running statistics), so that the averaged weights are scored
with statistics that belong to them.
"""

from __future__ import annotations

from typing import Any

import torch
from torch import nn


class WeightAverage:
    """An EMA of ``model``'s parameters and floating buffers, updated after every step.

    Args:
        model: the module whose weights are averaged (its state_dict keys are kept).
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
        self.average = {key: value.detach().clone() for key, value in model.state_dict().items()}
        self._float_keys = [key for key, value in self.average.items() if value.is_floating_point()]

    def current_decay(self) -> float:
        return min(self.decay, (1.0 + self.updates) / (self.warmup + self.updates))

    @torch.no_grad()
    def update(self, model: nn.Module) -> None:
        """Move the average towards ``model``'s weights now (integer buffers are copied)."""
        weight = 1.0 - self.current_decay()
        current = model.state_dict()
        averaged = [self.average[key] for key in self._float_keys]
        torch._foreach_lerp_(averaged, [current[key].detach().to(averaged[i].dtype)
                                        for i, key in enumerate(self._float_keys)], weight)
        for key, value in self.average.items():
            if not value.is_floating_point():
                value.copy_(current[key])
        self.updates += 1

    def weights(self) -> dict[str, torch.Tensor]:
        """The averaged state_dict (loads into the model it was made from)."""
        return self.average

    def state_dict(self) -> dict[str, Any]:
        return {"decay": self.decay, "warmup": self.warmup, "updates": self.updates}

    def load_state_dict(self, state: dict[str, Any], weights: dict[str, torch.Tensor]) -> None:
        """Restore the counter from ``state`` and the average from ``weights`` (a checkpoint's model)."""
        missing = sorted(set(self.average) - set(weights))
        if missing:
            raise KeyError(f"the averaged weights lack {len(missing)} key(s), e.g. {missing[0]!r}")
        for key, value in self.average.items():
            value.copy_(weights[key])
        self.updates = int(state.get("updates", 0))


class swapped_in:  # noqa: N801 - used as a context manager, like torch.no_grad
    """Run a block with ``average``'s weights loaded into ``model``; put the trained ones back after."""

    def __init__(self, model: nn.Module, average: WeightAverage | None) -> None:
        self.model, self.average = model, average
        self._saved: dict[str, torch.Tensor] | None = None

    def __enter__(self) -> nn.Module:
        if self.average is not None:
            self._saved = {key: value.detach().clone() for key, value in self.model.state_dict().items()}
            self.model.load_state_dict(self.average.weights())
        return self.model

    def __exit__(self, *exc: object) -> None:
        if self._saved is not None:
            self.model.load_state_dict(self._saved)
            self._saved = None
