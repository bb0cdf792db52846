"""Progress bar and run statistics for ``python -m simgen``.

The bar shows samples per second (never inverted to s/sample, so rates of different
runs read the same way) and the ETA; the statistics become the run summary that is
printed at the end and stored next to the dataset, so a cluster run can be audited
shard by shard after the fact.
"""

from __future__ import annotations

import socket
import time
from collections import Counter
from dataclasses import dataclass, field
from datetime import datetime, timezone
from typing import Any

from tqdm import tqdm

_BAR_FORMAT = "{l_bar}{bar}| {n_fmt}/{total_fmt} [{elapsed}<{remaining}, {rate_noinv_fmt}{postfix}]"


def utc_now() -> str:
    return datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")


@dataclass(frozen=True)
class SampleResult:
    """What a worker reports back for one sample index (small: the arrays stay on disk).

    ``timing`` holds seconds per stage summed over all attempts, as the sampler reports
    them (CPU time), plus ``write`` (wall time: it waits on the disk); ``cpu_s`` is the
    worker's process CPU time spent on this index, writing included.
    """

    index: int
    accepted: bool
    attempts: int
    rejections: tuple[str, ...]
    timing: dict[str, float]
    cpu_s: float
    wall_s: float


@dataclass
class RunStats:
    """Counts and times for one invocation of the generator (one shard)."""

    shard: int
    num_shards: int
    workers: int
    planned: int  # indices of this shard in [start, start + n)
    skipped: int  # already finished before this run
    accepted: int = 0
    failed: int = 0  # every attempt rejected
    attempts: int = 0
    rejections: Counter = field(default_factory=Counter)
    timing: Counter = field(default_factory=Counter)
    cpu_s: float = 0.0
    started_utc: str = field(default_factory=utc_now)
    _t0: float = field(default_factory=time.perf_counter)

    def add(self, result: SampleResult) -> None:
        self.accepted += int(result.accepted)
        self.failed += int(not result.accepted)
        self.attempts += result.attempts
        self.rejections.update(result.rejections)
        self.timing.update(result.timing)
        self.cpu_s += result.cpu_s

    @property
    def processed(self) -> int:
        return self.accepted + self.failed

    def summary(self, status: str) -> dict[str, Any]:
        """JSON-able summary; per-sample figures divide by the samples processed now."""
        wall = time.perf_counter() - self._t0
        done = max(self.processed, 1)
        rejected = sum(self.rejections.values())
        return {
            "status": status,
            "shard": self.shard,
            "num_shards": self.num_shards,
            "workers": self.workers,
            "host": socket.gethostname(),
            "started_utc": self.started_utc,
            "finished_utc": utc_now(),
            "planned": self.planned,
            "skipped_existing": self.skipped,
            "accepted": self.accepted,
            "failed": self.failed,
            "attempts": self.attempts,
            "rejected_attempts": rejected,
            "rejections_by_reason": dict(sorted(self.rejections.items())),
            "rejection_rate": rejected / self.attempts if self.attempts else 0.0,
            "wall_s": round(wall, 3),
            "cpu_s": round(self.cpu_s, 3),
            "s_per_sample": round(wall / done, 4),
            "cpu_s_per_sample": round(self.cpu_s / done, 4),
            "samples_per_s": round(self.processed / wall, 4) if wall > 0 else 0.0,
            "stage_s_per_sample": {k: round(v / done, 4) for k, v in sorted(self.timing.items())},
        }


def format_summary(summary: dict[str, Any]) -> str:
    """A few human lines for the end of a run."""
    reasons = ", ".join(f"{k}: {v}" for k, v in summary["rejections_by_reason"].items()) or "none"
    stages = ", ".join(f"{k} {v:.3f}" for k, v in summary["stage_s_per_sample"].items()) or "-"
    return (
        f"simgen shard {summary['shard']}/{summary['num_shards']} {summary['status']}: "
        f"{summary['accepted']} accepted, {summary['failed']} failed (all attempts rejected), "
        f"{summary['skipped_existing']} already done\n"
        f"  rejected attempts {summary['rejected_attempts']} of {summary['attempts']} "
        f"({100 * summary['rejection_rate']:.1f}%): {reasons}\n"
        f"  wall {summary['wall_s']:.1f} s, {summary['s_per_sample']:.3f} s/sample, "
        f"{summary['samples_per_s']:.3f} samples/s, CPU {summary['cpu_s']:.1f} s "
        f"({summary['cpu_s_per_sample']:.3f} s/sample, {summary['workers']} worker(s))\n"
        f"  stage s/sample: {stages}"
    )


class ProgressBar:
    """tqdm bar over the samples still to generate, with accepted/rejected counts."""

    def __init__(self, total: int, enabled: bool, description: str) -> None:
        self._bar = tqdm(total=total, unit="sample", desc=description, disable=not enabled,
                         bar_format=_BAR_FORMAT, dynamic_ncols=True, smoothing=0.1)

    def update(self, stats: RunStats) -> None:
        self._bar.set_postfix_str(f"ok={stats.accepted} failed={stats.failed} "
                                  f"rejected={sum(stats.rejections.values())}", refresh=False)
        self._bar.update(1)

    def close(self) -> None:
        self._bar.close()
