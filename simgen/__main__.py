"""``python -m simgen n=200 out=DIR seed=0 [shard=k num_shards=N workers=W] [group=option ...]``.

Thin Hydra entry point: compose conf/generate.yaml and hand it to :func:`simgen.runner.run`.
See docs/simgen_cli.md.
"""

from __future__ import annotations

import hydra
from omegaconf import DictConfig

from simgen.runner import run


@hydra.main(version_base="1.3", config_path="../conf", config_name="generate")
def main(cfg: DictConfig) -> None:
    run(cfg)


if __name__ == "__main__":
    main()
