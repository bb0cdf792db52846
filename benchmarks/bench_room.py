"""Benchmark the room scene: what the finite table, the room and the hard negatives cost per sample.

Method: compose conf/generate.yaml twice, once with ``scene=room`` and once with
``scene=table_clutter`` (plus any Hydra overrides given on the command line; by default
``camera.aspect=1:1``, i.e. 512x512 frames), build one sampler each in this process, render
one warm-up sample each (GL context, shaders, imports), then generate samples 0..n-1
alternating between the two, so both see the same machine load. Reported: median and mean
CPU seconds (time.process_time) of each stage (build / simulate / render / label) over
the attempts that reached it (a rejected attempt is not rendered), and the room's extra
build + render time from those means. Build includes drawing the scene (room
textures included), simulate includes placing the hard negatives; the simulation itself is
the same for both (the table plane is infinite for contact), so its difference is noise.
Usage:
    MUJOCO_GL=egl python benchmarks/bench_room.py --n 6 [hydra overrides]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

CONF = str(Path(__file__).resolve().parents[1] / "conf")
STAGES = ("build", "simulate", "render", "label")


def _sampler(scene: str, overrides: list[str]):
    from hydra import compose, initialize_config_dir
    from hydra.utils import instantiate

    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        cfg = compose("generate", overrides=[f"scene={scene}", *overrides])
    return instantiate(cfg.sampler)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=6)
    parser.add_argument("--seed", type=int, default=0)
    args, overrides = parser.parse_known_args()
    overrides = overrides or ["camera.aspect=1:1"]
    samplers = {name: _sampler(name, overrides) for name in ("room", "table_clutter")}
    for sampler in samplers.values():
        sampler.generate(args.seed + 10_000, 0)
    timing: dict[str, list[dict]] = {name: [] for name in samplers}
    accepted = {name: 0 for name in samplers}
    for index in range(args.n):
        for name, sampler in samplers.items():
            out = sampler.generate(args.seed, index)
            timing[name].append(out.timing)
            accepted[name] += out.accepted
    print(f"{args.n} samples each, overrides {overrides}; CPU ms per attempt that reached the stage, median (mean)")
    means = {}
    for name, rows in timing.items():
        table = np.array([[row[s] for s in STAGES] for row in rows]) * 1e3
        reached = np.where(table > 0, table, np.nan)  # a stage an attempt never reached reads 0
        med, mean = np.nanmedian(reached, 0), np.nanmean(reached, 0)
        means[name] = dict(zip(STAGES, mean))
        cells = "  ".join(f"{s} {m:6.1f} ({a:6.1f})" for s, m, a in zip(STAGES, med, mean))
        print(f"  {name:14s} {cells}  accepted {accepted[name]}/{args.n}")
    extra = {s: means["room"][s] - means["table_clutter"][s] for s in ("build", "render")}
    print(f"room extra (means): build {extra['build']:+.1f} ms, render {extra['render']:+.1f} ms, "
          f"total {sum(extra.values()):+.1f} ms")
    for sampler in samplers.values():
        sampler.close()


if __name__ == "__main__":
    main()
