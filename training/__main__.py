"""``python -m training experiment=...``: train DenseRegNet (see conf/train.yaml)."""

from __future__ import annotations

import hydra
from omegaconf import DictConfig


@hydra.main(version_base="1.3", config_path="../conf", config_name="train")
def main(cfg: DictConfig) -> None:
    from training.train import run

    run(cfg)


if __name__ == "__main__":
    main()
