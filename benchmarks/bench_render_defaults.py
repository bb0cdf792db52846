"""Render-stage CPU time per sample: the original camera, lights and shadow settings vs today's.

Method: one process; for each configuration a sampler is built from conf/generate.yaml with
the given overrides and generates the same indices (seed 5); the scene, towel and physics
are identical across configurations (their random streams do not depend on the camera or
the lights). A sample is timed only when it is accepted and reuses an existing GL context
(the first sample of each image size pays the 0.1-0.5 s context creation once per process).
Reported: the median of ``timing["render"]`` (both render passes, label-free effects) per
sample, and per 512x512-equivalent (render time x 512^2 / pixels), because a 16:9 frame
at short side 512 has 1.78x the pixels of the original square one. CPU time
(time.process_time, which counts llvmpipe's threads) is the figure to compare on a shared
machine; wall time is not printed.

    MUJOCO_GL=egl python benchmarks/bench_render_defaults.py --n 12 crumple=flat

Extra arguments are Hydra overrides applied to every configuration (``crumple=flat``
keeps the physics short; it does not change what is rendered per pixel much).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from hydra import compose, initialize_config_dir
from hydra.utils import instantiate

CONF = str(Path(__file__).resolve().parents[1] / "conf")
_NO_PHOTOMETRIC = ["render.effects.exposure_probability=0.0", "render.effects.white_balance_probability=0.0"]
_FIXED_SHADOWS = ["render.shadow_clip=1.0", "render.shadow_scale=0.6"]
#: cumulative steps from the original settings to today's defaults
CONFIGS = {
    "original (close_square, lamps, fixed shadows)": ["camera=close_square", "lights=lamps", *_FIXED_SHADOWS,
                                                      *_NO_PHOTOMETRIC],
    "+ robot camera": ["lights=lamps", *_FIXED_SHADOWS, *_NO_PHOTOMETRIC],
    "+ light styles": [*_FIXED_SHADOWS, *_NO_PHOTOMETRIC],
    "+ fitted shadow maps": [*_NO_PHOTOMETRIC],
    "+ exposure/white balance (defaults)": [],
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=12, help="indices per configuration")
    args, overrides = parser.parse_known_args()
    start = time.process_time()
    for name, config in CONFIGS.items():
        with initialize_config_dir(config_dir=CONF, version_base="1.3"):
            cfg = compose("generate", overrides=[*overrides, *config])
        sampler = instantiate(cfg.sampler)
        render, pixels = [], []
        for index in range(args.n):
            contexts = len(sampler._renderers)
            out = sampler.generate(seed=5, index=index)
            if out.accepted and len(sampler._renderers) == contexts:
                render.append(out.timing["render"])
                pixels.append(out.rgb.shape[0] * out.rgb.shape[1])
        sampler.close()
        r, p = np.asarray(render), np.asarray(pixels, dtype=np.float64)
        print(f"{name:46s} n={len(r):2d}  render {np.median(r):.3f} s/sample  "
              f"{np.median(r * 512 ** 2 / p):.3f} s per 512x512-equivalent  (mean {p.mean() / 1e6:.3f} Mpx)",
              flush=True)
    print(f"total CPU {time.process_time() - start:.1f} s")


if __name__ == "__main__":
    main()
