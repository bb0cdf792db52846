"""Multi-process training through torchrun (DDP): process-group setup and small helpers.

torchrun sets RANK, LOCAL_RANK and WORLD_SIZE; without them we run as a single process.
Reading torchrun's own variables is the launcher's contract, not experiment selection.
GPUs use NCCL, CPUs gloo (so a 2-process run is testable on this machine).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import torch
import torch.distributed as dist


@dataclass(frozen=True)
class DistributedContext:
    rank: int = 0
    local_rank: int = 0
    world_size: int = 1

    @property
    def enabled(self) -> bool:
        return self.world_size > 1

    @property
    def is_main(self) -> bool:
        return self.rank == 0


def launched_by_torchrun() -> bool:
    return "RANK" in os.environ and "WORLD_SIZE" in os.environ


def setup_distributed(device: torch.device) -> DistributedContext:
    """Join the process group torchrun prepared (no-op for a single process)."""
    if not launched_by_torchrun() or int(os.environ["WORLD_SIZE"]) <= 1:
        return DistributedContext()
    context = DistributedContext(rank=int(os.environ["RANK"]), local_rank=int(os.environ.get("LOCAL_RANK", 0)),
                                 world_size=int(os.environ["WORLD_SIZE"]))
    if not dist.is_initialized():
        backend = "nccl" if device.type == "cuda" else "gloo"
        if device.type == "cuda":
            torch.cuda.set_device(context.local_rank)
        dist.init_process_group(backend=backend)
    return context


def pick_device(requested: str, context_local_rank: int = 0) -> torch.device:
    """"auto" -> the local GPU when there is one, else CPU."""
    if requested == "auto":
        return torch.device(f"cuda:{context_local_rank}") if torch.cuda.is_available() else torch.device("cpu")
    device = torch.device(requested)
    if device.type == "cuda" and not torch.cuda.is_available():
        raise RuntimeError(f"device={requested!r} but CUDA is not available; use device=cpu or device=auto")
    return device


def local_rank_from_env() -> int:
    return int(os.environ.get("LOCAL_RANK", 0))


def barrier(context: DistributedContext) -> None:
    if context.enabled:
        dist.barrier()


def broadcast_flag(flag: bool, context: DistributedContext, device: torch.device) -> bool:
    """Rank 0's decision for everyone (e.g. "the time budget is spent, stop")."""
    if not context.enabled:
        return flag
    tensor = torch.tensor([1 if flag else 0], device=device)
    dist.broadcast(tensor, src=0)
    return bool(tensor.item())


def broadcast_scalar(value: float, context: DistributedContext, device: torch.device) -> float:
    """Rank 0's number for everyone (e.g. the measured seconds per step that size the schedule)."""
    if not context.enabled:
        return float(value)
    tensor = torch.tensor([float(value)], dtype=torch.float64, device=device)
    dist.broadcast(tensor, src=0)
    return float(tensor.item())


def cleanup_distributed(context: DistributedContext) -> None:
    if context.enabled and dist.is_initialized():
        dist.destroy_process_group()
