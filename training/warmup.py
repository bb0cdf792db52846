"""Linear learning-rate warm-up on top of any scheduler (``trainer.warmup_steps``).

The decoder and heads start from random weights while the encoder is ImageNet-pretrained.
Their first gradients are large and point nowhere in particular, and Adam normalises every
step to about the learning rate. At the full rate from step 0, the first updates move the
pretrained encoder as far as the random decoder asks. Ramping the rate up over the first steps
lets the decoder find its footing before the encoder is moved much.

The factor scales the rate only for the optimiser step. The scheduler keeps its own values, so
PolynomialLR's recursive update, and ``trainer.fit_to_budget``'s changes to its end, are not
disturbed. It depends on the global step alone, so a resumed run warms up exactly as a straight one.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import torch


def warmup_factor(step: int, warmup_steps: int) -> float:
    """The share of the scheduled rate for optimiser step ``step`` (0-based): (step + 1) / warmup_steps, at most 1."""
    if warmup_steps < 0:
        raise ValueError(f"trainer.warmup_steps must be >= 0 (0 = no warm-up), got {warmup_steps}")
    if warmup_steps == 0:
        return 1.0
    return min(1.0, (step + 1) / warmup_steps)


@contextmanager
def scaled_learning_rate(optimizer: torch.optim.Optimizer, factor: float) -> Iterator[None]:
    """Run the block (the optimiser step) with every group's rate times ``factor``, then restore the scheduled rates."""
    if factor == 1.0:
        yield
        return
    scheduled = [group["lr"] for group in optimizer.param_groups]
    for group in optimizer.param_groups:
        group["lr"] = group["lr"] * factor
    try:
        yield
    finally:
        for group, rate in zip(optimizer.param_groups, scheduled):
            group["lr"] = rate
