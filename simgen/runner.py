"""Generate a synthetic towel dataset: shards, resume, a local worker pool, the index.

``python -m simgen`` calls :func:`run`, which turns the config into explicit arguments
for :func:`generate_dataset`. Guarantees, all derived from files on disk:

- Sample i is a pure function of (seed, i): the sampler seeds itself from them, so a
  shard, a worker or a rerun produces the very same files for index i.
- Resume: an index whose meta file (written last) or rejection record exists is
  skipped; partial files of an interrupted sample are deleted and regenerated.
- Views: with ``views_per_configuration`` V, samples cV .. cV + V - 1 are views of one
  simulated configuration c; a worker gets them as one task and a shard owns all of them
  (c % num_shards == shard), so each configuration is simulated once.
- Shards (``i % num_shards == shard``, with V = 1) can write one folder concurrently: each writes
  only its own samples and its own summary; the shared annotations.json and
  manifest.json are rebuilt from the meta files under a lock and replaced atomically,
  periodically and at the end, so a killed run leaves a consistent dataset.
- Workers write their samples themselves (the images never cross a pipe, and JPEG/PNG
  encoding runs in parallel); the parent only collects small per-sample results.
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing
import multiprocessing.util
import os
import tempfile
import time
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from dataset_contract.writer import write_sample
from simgen.config import ConfigError
from simgen.dataset_index import (
    append_shard_summary,
    check_compatible,
    config_fingerprint,
    is_done,
    refresh_index,
    remove_stale_files,
    sample_stem,
    to_jsonable,
    write_rejection_record,
)
from simgen.progress import ProgressBar, RunStats, SampleResult, format_summary
from simgen.version import GENERATOR_VERSION

log = logging.getLogger(__name__)

#: Config keys that only steer a run; they never change a sample's content.
RUN_CONTROL_KEYS = ("n", "out", "shard", "num_shards", "workers", "start", "max_attempts",
                    "index_every_s", "progress")


def shard_of(index: int, num_shards: int, views_per_configuration: int = 1) -> int:
    """The shard that generates sample ``index``: its configuration (index // views) modulo
    num_shards, so the views of one simulated configuration never cost two simulations."""
    return (index // views_per_configuration) % num_shards


def shard_indices(start: int, n: int, shard: int, num_shards: int, views_per_configuration: int = 1) -> list[int]:
    """Indices in [start, start + n) that belong to ``shard`` (see :func:`shard_of`)."""
    if num_shards < 1 or not 0 <= shard < num_shards:
        raise ValueError(f"shard={shard} must lie in [0, num_shards={num_shards})")
    if n < 0 or start < 0:
        raise ValueError(f"n={n} and start={start} must be >= 0")
    return [i for i in range(start, start + n) if shard_of(i, num_shards, views_per_configuration) == shard]


def configuration_views(sampler_config: dict[str, Any]) -> int:
    """The sampler's views per simulated configuration (1 when the config does not set it)."""
    return int(sampler_config.get("views_per_configuration", 1) or 1)


def configuration_groups(indices: Sequence[int], views: int) -> list[list[int]]:
    """``indices`` (ascending) cut into runs of one configuration each: a worker's unit of work."""
    groups: list[list[int]] = []
    for index in indices:
        if groups and groups[-1][-1] // views == index // views:
            groups[-1].append(index)
        else:
            groups.append([index])
    return groups


def produce_sample(sampler: Any, root: Path, index: int, seed: int, max_attempts: int) -> SampleResult:
    """Generate index ``index`` (retrying rejected attempts) and write it to ``root``.

    Accepted: the sample's files, meta last, with the reasons of earlier rejected
    attempts under ``meta['rejected_attempts']``. All attempts rejected: a rejection
    record, so reruns skip it. Depth is converted from metres to the dataset's mm.
    """
    cpu0, wall0 = time.process_time(), time.perf_counter()
    reasons: list[str] = []
    timing: dict[str, float] = {}
    outcome = None
    for attempt in range(max_attempts):
        try:
            outcome = sampler.generate(seed, index, attempt)
        except Exception as exc:
            raise RuntimeError(f"sample {index} (seed={seed}, attempt={attempt}) raised "
                               f"{type(exc).__name__}: {exc}") from exc
        for stage, seconds in (outcome.timing or {}).items():
            timing[stage] = timing.get(stage, 0.0) + float(seconds)
        if outcome.accepted:
            break
        reasons.append(str(outcome.rejection_reason or "unspecified"))
    accepted = bool(outcome is not None and outcome.accepted)
    t_write = time.perf_counter()
    if accepted:
        meta = to_jsonable(dict(outcome.meta))
        meta["rejected_attempts"] = reasons
        write_sample(root, sample_stem(index), outcome.rgb, np.asarray(outcome.points).reshape(-1, 4),
                     depth_mm=np.asarray(outcome.depth_m, dtype=np.float32) * np.float32(1000.0),
                     mask=outcome.towel_mask, instance=outcome.instance_mask, meta=meta)
    else:
        write_rejection_record(root, index, seed, reasons)
    timing["write"] = timing.get("write", 0.0) + time.perf_counter() - t_write
    return SampleResult(index=index, accepted=accepted, attempts=len(reasons) + int(accepted),
                        rejections=tuple(reasons), timing=timing, cpu_s=time.process_time() - cpu0,
                        wall_s=time.perf_counter() - wall0)


# --- worker processes -------------------------------------------------------------------
# One sampler per worker process, built on its first task (not in a Pool initializer: a
# failing initializer makes multiprocessing respawn workers forever instead of raising).
_worker_sampler: Any = None


def _close_worker_sampler() -> None:
    global _worker_sampler
    if _worker_sampler is not None:
        _worker_sampler.close()
        _worker_sampler = None


def _worker_task(task: tuple[dict[str, Any], str, list[int], int, int]) -> list[SampleResult]:
    global _worker_sampler
    sampler_config, root, indices, seed, max_attempts = task
    if _worker_sampler is None:
        _worker_sampler = build_sampler(sampler_config)
        # Runs when the pool shuts its workers down cleanly (close + join).
        multiprocessing.util.Finalize(None, _close_worker_sampler, exitpriority=10)
    return [produce_sample(_worker_sampler, Path(root), index, seed, max_attempts) for index in indices]


def build_sampler(sampler_config: dict[str, Any]) -> Any:
    """Instantiate the sampler node (``_target_`` config) exactly as the workers do."""
    import hydra.utils

    return hydra.utils.instantiate(sampler_config)


def _results(sampler: Any, sampler_config: dict[str, Any], root: Path, todo: Sequence[int], seed: int,
             max_attempts: int, workers: int) -> Iterator[SampleResult]:
    """Yield results as samples finish: in-process with ``sampler`` for one worker, else a
    spawn pool whose workers build their own from ``sampler_config``."""
    if not todo:  # a finished folder: nothing to hand out (a pool of 0 processes is an error)
        return
    if workers <= 1:
        for index in todo:
            yield produce_sample(sampler, root, index, seed, max_attempts)
        return
    # one task per configuration: its views share one simulation in the worker's sampler
    groups = configuration_groups(todo, configuration_views(sampler_config))
    tasks = [(sampler_config, str(root), group, seed, max_attempts) for group in groups]
    # spawn: a fork would copy GL/EGL state and MuJoCo threads, which is unsafe.
    pool = multiprocessing.get_context("spawn").Pool(processes=min(workers, len(tasks)))
    try:
        for results in pool.imap_unordered(_worker_task, tasks, chunksize=1):
            yield from results
        pool.close()
    except BaseException:
        pool.terminate()
        raise
    finally:
        pool.join()


def generate_dataset(sampler_config: dict[str, Any], out: str | Path, seed: int, indices: Sequence[int],
                     shard: int = 0, num_shards: int = 1, workers: int = 1, max_attempts: int = 5,
                     index_every_s: float = 60.0, progress: bool = True,
                     manifest_base: dict[str, Any] | None = None) -> dict[str, Any]:
    """Generate the not-yet-finished ``indices`` into ``out``; return the run summary.

    ``sampler_config`` is a plain ``_target_`` dict (picklable, sent to the workers).
    ``manifest_base`` is stored in manifest.json (config, versions); the dataset-wide
    counts, rejection statistics and tags are added from the files on disk.
    """
    root = Path(out).expanduser().resolve()
    if max_attempts < 1:
        raise ValueError(f"max_attempts={max_attempts} must be >= 1")
    sample_config = {"seed": seed, "sampler": sampler_config}
    check_compatible(root, sample_config)
    base = {**(manifest_base or {}), "seed": seed, "sample_config": sample_config,
            "config_fingerprint": config_fingerprint(sample_config)}

    views = configuration_views(sampler_config)

    def owns(i: int) -> bool:
        return shard_of(i, num_shards, views) == shard

    removed = remove_stale_files(root, owns)
    if removed:
        log.info("removed %d partial/temporary files of interrupted samples", removed)
    todo = [i for i in indices if not is_done(root, i)]
    # Build a sampler before writing anything: a bad config fails here, naming its key.
    sampler = build_sampler(sampler_config) if todo else None
    if sampler is not None and workers > 1:
        sampler.close()  # the workers build their own
        sampler = None
    stats = RunStats(shard=shard, num_shards=num_shards, workers=workers, planned=len(indices),
                     skipped=len(indices) - len(todo))
    bar = ProgressBar(total=len(todo), enabled=progress, description=f"simgen {shard}/{num_shards}")
    status = "interrupted"
    try:
        refresh_index(root, base)  # writes the manifest at once, so check_compatible guards later runs
        last_refresh = time.monotonic()
        with contextlib.closing(_results(sampler, sampler_config, root, todo, seed,
                                                max_attempts, workers)) as results:
            for result in results:
                stats.add(result)
                bar.update(stats)
                if time.monotonic() - last_refresh >= index_every_s:
                    refresh_index(root, base)
                    last_refresh = time.monotonic()
        status = "complete"
    finally:
        bar.close()
        if sampler is not None:
            sampler.close()
        summary = stats.summary(status)
        append_shard_summary(root, summary)
        total = refresh_index(root, base)
        log.info("%s\n  dataset %s now holds %d samples", format_summary(summary), root, total)
    return summary


#: Smallest frame side simgen draws: below it no towel fits and every corner is out of frame.
MIN_FRAME_SIDE = 32


def _integer(cfg: Any, key: str, minimum: int) -> int:
    value = cfg.get(key) if hasattr(cfg, "get") else getattr(cfg, key)
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ConfigError(f"config key '{key}' must be an integer >= {minimum}, got {value!r}")
    return value


def check_run_config(cfg: Any, out: Path) -> None:
    """Refuse a run that could only fail or write nothing useful, before any file is written.

    Each check names the key (or the path), so ``python -m simgen`` can print one line and
    exit with status 2 instead of a traceback, a poisoned output folder or an empty dataset.
    """
    _integer(cfg, "n", 1)
    _integer(cfg, "seed", 0)
    _integer(cfg, "start", 0)
    _integer(cfg, "workers", 1)
    _integer(cfg, "max_attempts", 1)
    num_shards = _integer(cfg, "num_shards", 1)
    shard = _integer(cfg, "shard", 0)
    if shard >= num_shards:
        raise ConfigError(f"config key 'shard' must be below num_shards ({num_shards}), got {shard}")
    camera = cfg.get("camera") or {}
    for key in ("width", "height", "short_side"):
        value = camera.get(key)
        if value is not None and (not isinstance(value, int) or value < MIN_FRAME_SIDE):
            raise ConfigError(f"config key 'camera.{key}' must be an integer >= {MIN_FRAME_SIDE} pixels, "
                              f"got {value!r}")
    if out.exists() and not out.is_dir():
        raise ConfigError(f"out={out} is a file, not a dataset folder")
    existing = next((p for p in [out, *out.parents] if p.exists()), None)
    try:  # a real write beats os.access (root passes it on read-only mounts), and leaves nothing
        os.rmdir(tempfile.mkdtemp(prefix=".simgen-write-check-", dir=existing))
    except (OSError, TypeError) as err:
        raise ConfigError(f"out={out} cannot be created: {existing or out} is not writable ({err})") from None


def run(cfg: Any) -> dict[str, Any]:
    """Entry of ``python -m simgen``: check and unpack the composed config, then generate."""
    from hydra.utils import to_absolute_path
    from omegaconf import OmegaConf

    out = Path(to_absolute_path(str(cfg.out)))
    check_run_config(cfg, out)
    resolved = OmegaConf.to_container(cfg, resolve=True, throw_on_missing=True)
    sampler_config = resolved["sampler"]
    from simgen.sampler import TowelSampler

    # every sampler key is checked here, before the manifest or any sample is written
    TowelSampler(**{k: v for k, v in sampler_config.items() if k != "_target_"}).close()
    indices = shard_indices(int(cfg.start), int(cfg.n), int(cfg.shard), int(cfg.num_shards),
                            configuration_views(sampler_config))
    manifest_base = {
        "generator": "simgen",
        "generator_version": GENERATOR_VERSION,
        "config": resolved,
        "texture_split": {"textures": resolved.get("textures")},
    }
    return generate_dataset(sampler_config, to_absolute_path(str(cfg.out)), seed=int(cfg.seed), indices=indices,
                            shard=int(cfg.shard), num_shards=int(cfg.num_shards), workers=int(cfg.workers),
                            max_attempts=int(cfg.max_attempts), index_every_s=float(cfg.index_every_s),
                            progress=bool(cfg.progress), manifest_base=manifest_base)
