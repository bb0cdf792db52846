"""A sampler that yields (epoch, index) pairs: the augmentation's randomness then depends
only on (seed, epoch, index), never on which worker loads a sample or on how often a
DataLoader iterator was recreated (which is what makes resume exact).

It also shards for DDP (rank::world_size, padded like DistributedSampler) and can skip
the batches already consumed in the current epoch, for a mid-epoch resume.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence

import torch
from torch.utils.data import Sampler


class EpochSampler(Sampler):
    """Shuffled (or ordered) indices of one epoch for one rank, as (epoch, index) pairs.

    The permutation is a pure function of (seed, epoch): every rank computes the same one
    and takes its own slice. With ``weights`` an epoch is ``num_samples`` draws with
    replacement in proportion to them, again a pure function of (seed, epoch).
    """

    def __init__(self, num_samples: int, shuffle: bool = True, seed: int = 0, rank: int = 0,
                 world_size: int = 1, drop_last: bool = False, weights: Sequence[float] | None = None) -> None:
        if num_samples <= 0:
            raise ValueError("EpochSampler needs at least one sample (is the dataset or its split empty?)")
        if weights is not None and len(weights) != num_samples:
            raise ValueError(f"EpochSampler got {len(weights)} weights for {num_samples} samples")
        self.weights = torch.as_tensor(weights, dtype=torch.float64) if weights is not None else None
        self.num_samples = num_samples
        self.shuffle = shuffle
        self.seed = seed
        self.rank = rank
        self.world_size = world_size
        self.drop_last = drop_last
        self.epoch = 0
        self.skip = 0
        if drop_last:
            self.per_rank = num_samples // world_size
        else:
            self.per_rank = -(-num_samples // world_size)

    def set_epoch(self, epoch: int, skip: int = 0) -> None:
        """Select the epoch; ``skip`` drops that many of this rank's first samples."""
        self.epoch = int(epoch)
        self.skip = int(skip)

    def epoch_indices(self) -> list[int]:
        if self.shuffle:
            generator = torch.Generator()
            generator.manual_seed(self.seed * 1_000_003 + self.epoch)
            if self.weights is not None:  # as many draws as samples, with replacement, by weight
                order = torch.multinomial(self.weights, self.num_samples, replacement=True,
                                          generator=generator).tolist()
            else:
                order = torch.randperm(self.num_samples, generator=generator).tolist()
        else:
            order = list(range(self.num_samples))
        total = self.per_rank * self.world_size
        if total > len(order):
            order += order[: total - len(order)]
        return order[:total][self.rank::self.world_size]

    def __iter__(self) -> Iterator[tuple[int, int]]:
        for index in self.epoch_indices()[self.skip:]:
            yield (self.epoch, index)

    def __len__(self) -> int:
        return max(self.per_rank - self.skip, 0)
