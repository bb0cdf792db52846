"""Benchmark simgen: CPU seconds per accepted 512x512 sample, its breakdown, and 2-worker scaling.

Method: compose conf/generate.yaml (plus any Hydra overrides given on the command line),
build one TowelSampler per process, and generate samples 0..n-1 the way the runner does
(retry attempts until accepted, then write RGB, depth, mask, instance mask and labels in
the canonical layout). Reported:
- CPU s per accepted sample (time.process_time, so other jobs on a shared machine do not
  inflate it), split into build / simulate / render / label / write, rejected attempts
  included in the total;
- the rejection rate by reason;
- throughput with 1 and with 2 worker processes (wall clock, same samples), and the ratio.
Each worker process builds its sampler and renders one warm-up sample (GL context, shader
compilation, imports) before the clock starts; samples are handed out one configuration per
task (its ``views_per_configuration`` views share one simulation, as in the runner). Usage:
    MUJOCO_GL=egl python benchmarks/bench_simgen.py --n 16 [hydra overrides, e.g. preset=fast]
"""

from __future__ import annotations

import argparse
import collections
import multiprocessing as mp
import os
import tempfile
import time
from pathlib import Path

import numpy as np

CONF = str(Path(__file__).resolve().parents[1] / "conf")
MAX_ATTEMPTS = 10


def _compose(overrides: list[str]):
    from hydra import compose, initialize_config_dir

    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        return compose("generate", overrides=overrides)


def _make_sampler(overrides: list[str]):
    from hydra.utils import instantiate

    cfg = _compose(overrides)
    return instantiate(cfg.sampler), int(cfg.seed)


def _write(root: Path, index: int, out) -> None:
    from dataset_contract.writer import write_sample

    write_sample(root, f"{index:06d}", out.rgb, out.points, depth_mm=out.depth_m * np.float32(1000.0),
                 mask=out.towel_mask, instance=out.instance_mask, meta=out.meta)


_SAMPLER = None
_SEED = 0
_OUT: Path | None = None


def _init_worker(overrides: list[str], out_dir: str) -> None:
    """One sampler per worker process, warmed up (GL context, shaders, imports) before timing."""
    global _SAMPLER, _SEED, _OUT
    _SAMPLER, _SEED = _make_sampler(overrides)
    _OUT = Path(out_dir)
    _SAMPLER.generate(_SEED + 10_000, 0)


def _one_index(index: int) -> dict:
    """Generate (retrying rejected attempts) and write sample ``index``; CPU seconds per stage."""
    stages: dict[str, float] = collections.defaultdict(float)
    reasons: list[str] = []
    retries: list[int] = []
    hits: list[bool] = []
    cpu0 = time.process_time()
    for attempt in range(MAX_ATTEMPTS):
        out = _SAMPLER.generate(_SEED, index, attempt)
        for k, v in out.timing.items():
            stages[k] += v
        if out.accepted:
            configuration = out.meta.get("configuration") or {}
            retries.append(int(configuration.get("retries", 0)))
            hits.append(configuration.get("class") == configuration.get("target"))
            t = time.process_time()
            _write(_OUT, index, out)
            stages["write"] += time.process_time() - t
            break
        reasons.append(out.rejection_reason)
    return dict(cpu=time.process_time() - cpu0, stages=dict(stages), reasons=reasons, retries=retries, hits=hits)


def _one_configuration(indices: list[int]) -> list[dict]:
    return [_one_index(index) for index in indices]


def run_pool(overrides: list[str], groups: list[list[int]], workers: int, out_dir: str) -> dict:
    """All configurations on ``workers`` processes, one per task (no static load imbalance)."""
    ctx = mp.get_context("spawn")
    with ctx.Pool(workers, initializer=_init_worker, initargs=(overrides, out_dir)) as pool:
        pool.map(_noop, range(workers), chunksize=1)  # wait until every worker is warm
        wall0 = time.perf_counter()
        results = [r for group in pool.map(_one_configuration, groups, chunksize=1) for r in group]
        wall = time.perf_counter() - wall0
    stages: dict[str, float] = collections.defaultdict(float)
    reasons: collections.Counter = collections.Counter()
    for r in results:
        for k, v in r["stages"].items():
            stages[k] += v
        reasons.update(r["reasons"])
    return dict(cpu=sum(r["cpu"] for r in results), wall=wall, stages=dict(stages), reasons=dict(reasons),
                attempts=len(results) + sum(reasons.values()), samples=len(results),
                retries=[x for r in results for x in r["retries"]], hits=[x for r in results for x in r["hits"]])


def _noop(_: int) -> None:
    time.sleep(0.5)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--n", type=int, default=16, help="samples (a multiple of views_per_configuration "
                        "measures whole configurations)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("overrides", nargs="*", help="Hydra overrides for conf/generate.yaml")
    a = parser.parse_args()
    from simgen.runner import configuration_groups

    views = int(_compose(a.overrides).views_per_configuration)
    groups = configuration_groups(list(range(a.n)), views)
    with tempfile.TemporaryDirectory() as tmp:
        one = run_pool(a.overrides, groups, 1, f"{tmp}/w1")
        many = run_pool(a.overrides, groups, a.workers, f"{tmp}/w{a.workers}")
    n = one["samples"]
    print(f"simgen benchmark: {n} samples ({len(groups)} simulated configurations, {views} views each), "
          f"overrides={a.overrides or 'defaults'}")
    print(f"  CPU per accepted sample (1 process): {one['cpu'] / n:.3f} s   (wall {one['wall'] / n:.3f} s)")
    for stage in ("build", "simulate", "render", "label", "write"):  # primitive/* are parts of simulate
        print(f"    {stage:9s} {one['stages'].get(stage, 0.0) / n:.3f} s")
    primitives = {k.split("/", 1)[1]: v for k, v in one["stages"].items() if k.startswith("primitive/")}
    if primitives:
        print("  simulate, by primitive (CPU s per sample, retries included):")
        for name, seconds in sorted(primitives.items(), key=lambda kv: -kv[1]):
            print(f"    {name:16s} {seconds / n:.3f} s")
    if one["retries"]:
        print(f"  configuration retries: {np.mean(one['retries']):.2f} per sample (max {max(one['retries'])}); "
              f"target class reached in {np.mean(one['hits']):.0%} of samples")
    rejected = one["attempts"] - n
    print(f"  attempts {one['attempts']}, rejected {rejected} ({rejected / one['attempts']:.1%}): {one['reasons']}")
    tp1, tpn = n / one["wall"], n / many["wall"]
    print(f"  throughput 1 worker : {tp1:.3f} samples/s")
    print(f"  throughput {a.workers} workers: {tpn:.3f} samples/s   ratio {tpn / tp1:.2f}x (wall clock; "
          f"CPU/sample {many['cpu'] / n:.3f} s)")
    # On a machine shared with other jobs the wall-clock ratio measures the contention too, so
    # the load is printed: the ratio is meaningful when the load is below the core count.
    print(f"  machine load while measuring: {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")


if __name__ == "__main__":
    main()
