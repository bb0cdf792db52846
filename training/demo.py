"""``make demo`` / ``python -m training.demo``: the whole loop on a CPU, end to end.

1. Generate a small synthetic training set with simgen (training textures) and a held-out
   test set whose textures were never seen in training (the test texture split).
2. Train a small DenseRegNet (ImageNet MobileNetV2, offline weights) for a bounded time.
3. Pick the detection threshold on training images (never on the test set), evaluate on
   the held-out set with the evaluation package, and write runs/demo/report.md with the
   metrics table, the PR curve and an overlay gallery.

Every step resumes: generation skips finished samples (simgen's own resume), training
continues from last.pt within its time budget, evaluation is cheap and reruns.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import hydra
import numpy as np
from omegaconf import DictConfig, OmegaConf

from dataset_contract import open_dataset
from dataset_contract.io import atomic_write_bytes, atomic_write_json

DONE_MARKER = ".demo_generation.json"


def generate(out: Path, n: int, seed: int, workers: int, overrides: Sequence[str]) -> tuple[Path, float]:
    """Run ``python -m simgen`` unless this exact request already finished (marker file);
    returns (dataset root, wall seconds the generation took when it ran).

    simgen itself resumes an interrupted run (finished samples are skipped)."""
    request = {"n": n, "seed": seed, "overrides": list(overrides)}
    marker = out / DONE_MARKER
    if marker.is_file():
        recorded = json.loads(marker.read_text())
        if {k: recorded.get(k) for k in request} == request:
            print(f"[demo] {out}: already generated, skipping")
            return out, float(recorded.get("wall_seconds", float("nan")))
    command = [sys.executable, "-m", "simgen", f"n={n}", f"out={out}", f"seed={seed}", f"workers={workers}",
               *overrides]
    print("[demo] " + " ".join(command[1:]), flush=True)
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    start = time.monotonic()
    subprocess.run(command, check=True, env=env)
    seconds = time.monotonic() - start
    atomic_write_json(marker, {**request, "wall_seconds": seconds})
    return out, seconds


def choose_threshold(results: dict[str, Any], tau_name: str) -> float:
    """The score threshold of the best per-image F1 on the calibration (training) images."""
    threshold = results["metrics"].get(f"best_f1_threshold@{tau_name}")
    return float(threshold) if threshold is not None and np.isfinite(threshold) else 0.1


def evaluate_split(model, localizer, dataset, device: str, threshold: float, eval_size, candidate_threshold: float,
                   batch_size: int = 8) -> tuple[dict[str, Any], dict]:
    """(results dict, predictions) of one dataset at one evaluation resolution."""
    from evaluation import evaluate_predictions
    from training.inference import predict_dataset

    predictions = predict_dataset(model, localizer, dataset, device, batch_size=batch_size,
                                  threshold=candidate_threshold)
    results = evaluate_predictions(dataset.samples, predictions, eval_size=eval_size, score_threshold=threshold,
                                   breakdown_tags=None)
    return results, predictions


def format_report(sections: dict[str, Any]) -> str:
    """report.md from the collected numbers (tables come from the evaluation package)."""
    from evaluation.tables import ablation_table, methods_table, tag_table

    m = sections["test_native"]["metrics"]
    lines = [
        "# towelgrasp CPU demo",
        "",
        f"Held-out synthetic test set ({sections['num_test']} images, textures never seen in training), "
        f"model trained on {sections['num_train']} synthetic images.",
        "",
        f"**F1@20px = {100 * m['f1@20px']:.1f} %** (per-image averaged, native {sections['image_size']} "
        f"resolution, threshold {sections['threshold']:.3f} chosen on training images).",
        "",
        "## Metrics",
        "",
        ablation_table(sections["table_runs"]).render("markdown"),
        methods_table(sections["table_runs"]).render("markdown"),
        "Rows: `test (native)` evaluates in the generated images' own pixels; `test (768x768)` maps "
        "them to the paper's evaluation resolution first (a 20 px tolerance is then 3x stricter); "
        "`train (native)` is a sample of the training images (the generalisation gap).",
        "",
        f"Best F1@20px over the threshold sweep on the test set (an oracle, not the headline): "
        f"{100 * m.get('best_f1@20px', float('nan')):.1f} % at s={m.get('best_f1_threshold@20px', float('nan')):.3f}.",
        "",
        *_breakdown_section(sections["test_native"], sections.get("report_tags", ()), tag_table),
        "## Precision-recall (test, native resolution)",
        "",
        "![PR curve](pr_curve.png)",
        "",
        "## Overlay gallery (test)",
        "",
        "Green circles and arrows: labels; red dots and arrows: detections with their scores.",
        "",
        "![gallery](gallery/gallery.jpg)",
        "",
        "## Run",
        "",
        "| phase | minutes (wall) |",
        "|---|---:|",
    ]
    lines += [f"| {name} | {seconds / 60:.1f} |" for name, seconds in sections["timings"].items()]
    lines += ["", f"Training: {sections['train_steps']} steps, {sections['train_minutes']:.1f} min of training "
              f"time, model `{sections['model']}`, input {sections['channels']} at {sections['train_size']}.", "",
              "Command: `make demo` (= `python -m training.demo`; Hydra overrides as in conf/demo.yaml).", ""]
    return "\n".join(lines)


def _breakdown_section(results: dict[str, Any], tags: Sequence[str], tag_table) -> list[str]:
    """Markdown lines of the test results by simgen tag (crumple mode, visible corners, ...):
    where the detector fails, not just how often."""
    present = [tag for tag in tags if tag in results.get("by_tag", {})]
    if not present:
        return []
    return ["## Where it fails (test, native resolution)", "",
            tag_table({"test (native)": results}, tags=present).render("markdown")]


def run(cfg: DictConfig) -> dict[str, Any]:
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    timings: dict[str, float] = {}
    start = time.monotonic()

    gen = cfg.generation
    train_root, train_seconds = generate(out / "data" / "train", int(gen.train.n), int(gen.train.seed),
                                         int(gen.workers), [*gen.common_overrides, *gen.train.overrides])
    test_root, test_seconds = generate(out / "data" / "test", int(gen.test.n), int(gen.test.seed), int(gen.workers),
                                       [*gen.common_overrides, *gen.test.overrides])
    timings["generation (when it ran)"] = train_seconds + test_seconds

    # Imported after generation (which runs in subprocesses) so that they cost nothing if it fails.
    import torch
    from hydra import compose

    from evaluation.overlays import write_gallery
    from evaluation.plots import plot_pr_curve
    from training.checkpoint import load_checkpoint
    from training.data import TowelDataset
    from training.inference import GraspPointDetector
    from training.train import run as train_run

    torch.set_num_threads(int(cfg.threads))

    t = time.monotonic()
    run_dir = out / "train"
    train_cfg = compose(config_name="train", overrides=[*cfg.train_overrides, f"synthetic_root={train_root}",
                                                        f"run_dir={run_dir}"])
    train_run(train_cfg)
    timings["training (this invocation)"] = time.monotonic() - t

    t = time.monotonic()
    checkpoint = run_dir / "last.pt"
    detector = GraspPointDetector.from_checkpoint(checkpoint)
    model = detector.model
    state = load_checkpoint(checkpoint)  # the run's step, time and config, for the report
    dataset_args = {"size": detector.size, "channels": detector.channels, "max_depth_m": detector.max_depth_m,
                    "depth_encoding": detector.depth_encoding}
    calibration = TowelDataset(train_root, split="all", limit=int(cfg.calibration_images), **dataset_args)
    candidate = float(cfg.candidate_threshold)
    train_results, _ = evaluate_split(model, detector.localizer, calibration, "cpu", candidate, None, candidate)
    threshold = choose_threshold(train_results, "20px")
    train_results, _ = evaluate_split(model, detector.localizer, calibration, "cpu", threshold, None, candidate)
    test_set = TowelDataset(test_root, split="all", **dataset_args)
    native, predictions = evaluate_split(model, detector.localizer, test_set, "cpu", threshold, None, candidate)
    paper_scale, _ = evaluate_split(model, detector.localizer, test_set, "cpu", threshold, (768, 768), candidate)
    timings["evaluation"] = time.monotonic() - t

    from evaluation.evaluator import json_safe

    runs = {"test (native)": native, "test (768x768)": paper_scale, "train (native)": train_results}
    atomic_write_bytes(out / "results.json", json.dumps(json_safe(runs), indent=1).encode())
    plot_pr_curve({"test (native)": native}, out / "pr_curve.png")
    write_gallery(test_set.samples, predictions, out / "gallery", count=int(cfg.gallery_images))
    timings["total (this invocation)"] = time.monotonic() - start
    first = open_dataset(test_root)[0].load_rgb().shape
    train_state = state
    sections = {
        "test_native": native, "table_runs": runs, "num_test": len(test_set),
        "num_train": len(open_dataset(train_root)), "image_size": f"{first[1]}x{first[0]}", "threshold": threshold,
        "timings": timings, "train_steps": int(train_state["step"]),
        "train_minutes": float(train_state.get("elapsed_seconds", 0.0)) / 60,
        "model": state["model_config"].get("encoder"), "channels": detector.channels,
        "train_size": "x".join(str(v) for v in detector.size),
        "report_tags": list(cfg.get("report_tags") or []),
    }
    atomic_write_bytes(out / "report.md", format_report(sections).encode())
    summary = {"f1@20px": native["metrics"]["f1@20px"], "f1@20px_768": paper_scale["metrics"]["f1@20px"],
               "train_f1@20px": train_results["metrics"]["f1@20px"], "threshold": threshold,
               "minutes": timings["total (this invocation)"] / 60}
    print(f"[demo] {json.dumps(summary)}\n[demo] report: {out / 'report.md'}")
    return summary


@hydra.main(version_base="1.3", config_path="../conf", config_name="demo")
def main(cfg: DictConfig) -> None:
    OmegaConf.set_readonly(cfg, False)
    run(cfg)


if __name__ == "__main__":
    main()
