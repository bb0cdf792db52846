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
The first sample of each process (GL context creation, imports) is a warm-up and is not
timed. Usage:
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


def _make_sampler(overrides: list[str]):
    from hydra import compose, initialize_config_dir
    from hydra.utils import instantiate

    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        cfg = compose("generate", overrides=overrides)
    return instantiate(cfg.sampler), int(cfg.seed)


def _write(root: Path, index: int, out) -> None:
    from dataset_contract.writer import write_sample

    write_sample(root, f"{index:06d}", out.rgb, out.points, depth_mm=out.depth_m * np.float32(1000.0),
                 mask=out.towel_mask, instance=out.instance_mask, meta=out.meta)


def run_indices(args: tuple[list[str], list[int], str]) -> dict:
    """Generate and write the given indices in this process; returns CPU timings and reasons."""
    overrides, indices, out_dir = args
    sampler, seed = _make_sampler(overrides)
    root = Path(out_dir)
    # warm-up: GL context, shader compile, imports (not timed)
    sampler.generate(seed + 10_000, 0)
    stages = collections.defaultdict(float)
    reasons: collections.Counter = collections.Counter()
    attempts = 0
    wall0, cpu0 = time.perf_counter(), time.process_time()
    for index in indices:
        for attempt in range(MAX_ATTEMPTS):
            out = sampler.generate(seed, index, attempt)
            attempts += 1
            for k, v in out.timing.items():
                stages[k] += v
            if out.accepted:
                t = time.process_time()
                _write(root, index, out)
                stages["write"] += time.process_time() - t
                break
            reasons[out.rejection_reason] += 1
    sampler.close()
    return dict(cpu=time.process_time() - cpu0, wall=time.perf_counter() - wall0, stages=dict(stages),
                reasons=dict(reasons), attempts=attempts, samples=len(indices))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--n", type=int, default=16, help="samples per configuration")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("overrides", nargs="*", help="Hydra overrides for conf/generate.yaml")
    a = parser.parse_args()
    indices = list(range(a.n))
    ctx = mp.get_context("spawn")
    with tempfile.TemporaryDirectory() as tmp:
        with ctx.Pool(1) as pool:
            one = pool.map(run_indices, [(a.overrides, indices, f"{tmp}/w1")])[0]
        chunks = [indices[k::a.workers] for k in range(a.workers)]
        with ctx.Pool(a.workers) as pool:
            many = pool.map(run_indices, [(a.overrides, c, f"{tmp}/w{a.workers}") for c in chunks])
    n = one["samples"]
    print(f"simgen benchmark: {n} samples, overrides={a.overrides or 'defaults'}")
    print(f"  CPU per accepted sample (1 process): {one['cpu'] / n:.3f} s   (wall {one['wall'] / n:.3f} s)")
    for stage in ("build", "simulate", "render", "label", "write"):
        print(f"    {stage:9s} {one['stages'].get(stage, 0.0) / n:.3f} s")
    rejected = one["attempts"] - n
    print(f"  attempts {one['attempts']}, rejected {rejected} ({rejected / one['attempts']:.1%}): {one['reasons']}")
    wall_many = max(r["wall"] for r in many)
    tp1, tpn = n / one["wall"], n / wall_many
    print(f"  throughput 1 worker : {tp1:.3f} samples/s")
    cpu_many = sum(r["cpu"] for r in many) / n
    print(f"  throughput {a.workers} workers: {tpn:.3f} samples/s   ratio {tpn / tp1:.2f}x (wall clock; "
          f"CPU/sample {cpu_many:.3f} s)")
    # On a machine shared with other jobs the wall-clock ratio measures the contention too, so
    # the load is printed: the ratio is meaningful when the load is below the core count.
    print(f"  machine load while measuring: {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")


if __name__ == "__main__":
    main()
