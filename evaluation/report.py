"""Evaluate a dataset against a predictions file and write the report folder.

Library side of ``python -m evaluation``: the entry point only builds objects from the
config and calls :func:`evaluate_files` and :func:`write_report`.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from dataset_contract.io import atomic_write_bytes
from dataset_contract.predictions import read_predictions
from dataset_contract.reader import open_dataset
from dataset_contract.splits import Split, filter_samples
from evaluation.evaluator import CornerEvaluator, json_safe
from evaluation.plots import plot_pr_curve, plot_tag_bars
from evaluation.tables import paper_tables, write_tables


def evaluate_files(dataset_root: str | Path, predictions_path: str | Path, split: Split | None,
                   evaluator: CornerEvaluator) -> tuple[dict[str, Any], list, dict]:
    """Run ``evaluator`` over the ``split`` of a dataset; returns (results, samples, predictions)."""
    dataset = open_dataset(dataset_root)
    samples = filter_samples(dataset, split)
    if not samples:
        raise ValueError(f"split {split.name if split else 'all'!r} selects no image of {dataset_root}")
    predictions = read_predictions(predictions_path)
    evaluator.reset()
    for sample in samples:
        evaluator.process(sample, predictions.get(sample.key))
    results = evaluator.evaluate()
    keys = {s.key for s in samples}
    results["meta"].update({"split": split.name if split else "all", "dataset": str(dataset_root),
                            "predictions": str(predictions_path),
                            "unmatched_prediction_keys": len(set(predictions) - keys)})
    return results, samples, predictions


def format_tables(runs: Mapping[str, Mapping[str, Any]]) -> str:
    """The three paper tables as Markdown, for printing."""
    return "\n".join(t.render("markdown") for t in paper_tables(runs).values())


def write_report(runs: Mapping[str, Mapping[str, Any]], out_dir: str | Path) -> list[Path]:
    """results.json (``{run: results}``), tables (md/csv/tex) and PNG plots under ``out_dir``."""
    out_dir = Path(out_dir)
    paths = [out_dir / "results.json"]
    atomic_write_bytes(paths[0], json.dumps(json_safe(dict(runs)), indent=1, allow_nan=False).encode("utf-8"))
    paths += write_tables(runs, out_dir)
    paths.append(plot_pr_curve(runs, out_dir / "pr_curve.png"))
    if any(r["by_tag"] for r in runs.values()):
        paths.append(plot_tag_bars(runs, out_dir / "tag_bars.png"))
    return paths
