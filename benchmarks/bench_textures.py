"""Texture benchmark: CPU time simgen's texture source spends on one sample's textures
(a towel, the table and 3 clutter items at the default resolutions), against the 1.0 s
CPU budget of a whole 512x512 sample (bench_simgen.py measures the sample itself).

Why a benchmark and not a test: the figure is a timing, and this machine is shared and
noisy (it read 52 ms in a test run on 25 Dec with the machine in a slow phase, against
the 50 ms the test used to assert).

Method: the median over repeated samples of ``time.process_time`` after one warm-up
sample (photo decoding and lookup tables are cached once per process).

    .venv/bin/python benchmarks/bench_textures.py [--samples 24]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from simgen.config import TexturesConfig
from simgen.textures import TextureSource

SAMPLE_BUDGET_S = 1.0


def texture_costs(samples: int, seed: int = 6) -> list[float]:
    source = TextureSource.from_config(TexturesConfig())
    rng = np.random.default_rng(seed)
    source.table(rng), source.towel(rng, (0.3, 0.3))  # warm the caches
    costs = []
    for _ in range(samples):
        start = time.process_time()
        source.towel(rng, (0.35, 0.3))
        source.table(rng)
        for _ in range(3):
            source.clutter(rng)
        costs.append(time.process_time() - start)
    return costs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--samples", type=int, default=24)
    args = parser.parse_args()
    costs = texture_costs(args.samples)
    median = float(np.median(costs))
    print(f"textures per sample: median {1000 * median:.1f} ms of CPU over {args.samples} samples "
          f"({100 * median / SAMPLE_BUDGET_S:.1f} % of the {SAMPLE_BUDGET_S:.1f} s sample budget)")


if __name__ == "__main__":
    main()
