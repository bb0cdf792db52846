"""``python -m evaluation dataset=ROOT predictions=FILE split=test out=DIR``.

Thin Hydra entry point (conf/evaluate.yaml): builds the evaluator from its ``_target_``
node and calls the library (:mod:`evaluation.report`). Prints the paper-style tables.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import hydra
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf

from dataset_contract import DatasetError
from dataset_contract.cli import InputError, check_given, reports, run_app
from dataset_contract.resources import config_path
from dataset_contract.split_config import split_from_config
from evaluation.overlays import write_gallery
from evaluation.report import evaluate_files, format_tables, write_report


def run(cfg: DictConfig) -> dict[str, Any]:
    """Evaluate, write the report folder, print the tables; returns the results dict."""
    evaluator = instantiate(cfg.evaluator)
    split = split_from_config(OmegaConf.to_container(cfg.split, resolve=True))
    results, samples, predictions = evaluate_files(cfg.dataset, cfg.predictions, split, evaluator)
    runs = {cfg.run_name: results}
    out = Path(cfg.out)
    paths = write_report(runs, out)
    if cfg.overlays > 0:
        paths += write_gallery(samples, predictions, out, count=cfg.overlays,
                               score_threshold=getattr(evaluator, "score_threshold", None))
    print(format_tables(runs))
    print(f"wrote {len(paths)} files to {out}")
    return results


USAGE = "python -m evaluation dataset=ROOT predictions=FILE [split=test] [out=DIR]"


def check_inputs(cfg: DictConfig) -> None:
    """One line naming what is missing or wrong, before anything is read or written."""
    check_given(cfg, ("dataset", "predictions"), USAGE)
    if not Path(cfg.dataset).is_dir():
        raise InputError(f"dataset={cfg.dataset} is not a folder")
    if not Path(cfg.predictions).is_file():
        raise InputError(f"predictions={cfg.predictions} is not a file")
    out = Path(cfg.out)
    if out.exists() and not out.is_dir():
        raise InputError(f"out={out} is a file, not a folder")


@hydra.main(version_base="1.3", config_path=config_path(), config_name="evaluate")
@reports("evaluation", DatasetError)
def main(cfg: DictConfig) -> None:
    check_inputs(cfg)
    run(cfg)


def cli() -> None:
    """``python -m evaluation`` and its console script (pyproject.toml [project.scripts])."""
    run_app("evaluation", main)


if __name__ == "__main__":
    cli()
