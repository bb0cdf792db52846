"""DataLoaders with reproducible shuffling, augmentation and worker seeding."""

from __future__ import annotations

import random

import numpy as np
import torch
from torch.utils.data import DataLoader

from training.data.dataset import TowelDataset, collate
from training.data.sampler import EpochSampler


def seed_worker(worker_id: int) -> None:
    """Seed numpy and random in each worker from its torch seed (torch seeds workers
    distinctly, numpy and random it does not: forked workers would share one stream)."""
    worker_seed = torch.initial_seed() % 2**32
    np.random.seed(worker_seed)
    random.seed(worker_seed)


def build_loader(dataset: TowelDataset, batch_size: int, shuffle: bool, seed: int = 0, num_workers: int = 0,
                 rank: int = 0, world_size: int = 1, drop_last: bool = False) -> tuple[DataLoader, EpochSampler]:
    """(loader, sampler): call ``sampler.set_epoch(epoch, skip)`` before iterating an epoch.

    The loader has its own generator, so creating its iterator never draws from the global
    torch RNG (which dropout uses): resuming mid-run then replays the same dropout masks.
    Workers persist across epochs: restarting them cost about a second per epoch here
    (12 % of the steps of a 16-step epoch), and nothing in them depends on the epoch, since
    the sampler runs in the main process and augmentation is keyed by (seed, epoch, index).
    """
    sampler = EpochSampler(len(dataset), shuffle=shuffle, seed=seed, rank=rank, world_size=world_size,
                           drop_last=drop_last, weights=getattr(dataset, "sampling_weights", None) if shuffle else None)
    generator = torch.Generator()
    generator.manual_seed(seed)
    loader = DataLoader(dataset, batch_size=batch_size, sampler=sampler, num_workers=num_workers,
                        collate_fn=collate, drop_last=drop_last, worker_init_fn=seed_worker,
                        generator=generator, persistent_workers=num_workers > 0,
                        pin_memory=torch.cuda.is_available(), prefetch_factor=4 if num_workers > 0 else None)
    return loader, sampler
