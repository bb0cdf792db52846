"""``make demo`` / ``python -m pipeline.demo``: the whole loop on a CPU, end to end.

1. Generate a small synthetic training set with simgen (training textures, simgen's
   default robot-like camera: 1:1, 4:3 and 16:9 frames at one short side) and a held-out
   test set whose textures were never seen in training (the test texture split).
2. Train a small DenseRegNet (ImageNet MobileNetV2, offline weights) for a bounded time,
   on aspect-preserving random crops (``data.resize=short_side``).
3. Pick the detection threshold on training images (never on the test set), evaluate on
   the held-out set with the evaluation package (whole frames), and write
   runs/demo/report.md with the metrics table, the breakdowns (by ViCoS configuration
   class and by simgen tag), the PR curve and an overlay gallery; write
   runs/demo/detector.pt, the trained weights with that threshold stored, which
   ``training.predict`` and ``GraspPointDetector.from_checkpoint`` read as they are (the
   training checkpoint's threshold is the config's guess, not the calibrated one).
4. Run the shift suite (pipeline.shift_suite): held-out sets that each move one axis
   away from the training distribution, with their F1 as a ratio of in-distribution F1.
   Its sets are generated with the others, before training, so the training budget is
   what all the generation left.

Every step resumes: generation skips finished samples (simgen's own resume), training
continues from last.pt within its time budget, evaluation is cheap and reruns.
"""

from __future__ import annotations

import json
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NamedTuple

import hydra
import numpy as np
from omegaconf import DictConfig, OmegaConf

from dataset_contract import DatasetError, open_dataset
from dataset_contract.cli import (
    InputError,
    check_choice,
    check_integer,
    check_output_folder,
    check_positive_number,
    one_line,
    reports,
    run_app,
)
from dataset_contract.io import atomic_write_bytes
from dataset_contract.resources import config_path
from pipeline.shift_suite import generate_suite, run_suite, suite_enabled
from pipeline.stages import (
    calibrate_threshold,
    detector_dataset_args,
    evaluate_split,
    generate,
    release_state,
    with_command_line_overrides,
)

DEMO_COMMAND = "`make demo` (= `python -m pipeline.demo`; Hydra overrides as in conf/demo.yaml)"
#: The demo's detector file under ``out``: its weights with the threshold picked on training images.
DETECTOR_FILE = "detector.pt"


def generate_sets(cfg: DictConfig) -> tuple[Path, Path, float]:
    """The demo's training and held-out test sets (conf/demo.yaml ``generation``) under
    ``cfg.data_root``/{train,test}: generated, resumed, or skipped when already finished.
    Returns (train root, test root, wall seconds generation took when it ran). The
    method comparison (pipeline.compare) reuses the same sets through this function."""
    import subprocess

    data, gen = Path(cfg.data_root), cfg.generation
    roots, seconds = [], 0.0
    for split in ("train", "test"):
        try:
            root, took = generate(data / split, int(gen[split].n), int(gen[split].seed), int(gen.workers),
                                  [*gen.common_overrides, *gen[split].overrides])
        except subprocess.CalledProcessError:  # simgen printed why (e.g. a folder of another version)
            raise InputError(f"generating {data / split} failed: simgen's message is above") from None
        roots.append(root)
        seconds += took
    return roots[0], roots[1], seconds


def paper_scale_name(resize: str) -> str:
    """Row name of the paper-resolution evaluation: 768x768 (stretch) or short side 768."""
    return "test (768x768)" if resize == "stretch" else "test (short side 768)"


def configuration_table(results: dict[str, Any], tau: str = "20px"):
    """Results by ViCoS configuration class (tag ``configuration``), one row per class in
    the paper's Table III order, then "other"; classes without images show as such, so a
    class simgen never produced is visible rather than missing."""
    from dataset_contract.configurations import CONFIGURATION_CLASSES, DESCRIPTIONS, OTHER
    from evaluation.tables import Table

    groups = results.get("by_tag", {}).get("configuration", {})
    names = [*CONFIGURATION_CLASSES, OTHER, *sorted(set(groups) - {*CONFIGURATION_CLASSES, OTHER})]
    rows = []
    for name in names:
        metrics = groups.get(name)
        if metrics is None and name not in CONFIGURATION_CLASSES:
            continue
        cells = ["-", "-", "-"] if metrics is None else [
            _percent(metrics.get(f"precision@{tau}")), _percent(metrics.get(f"recall@{tau}")),
            _percent(metrics.get(f"f1@{tau}"))]
        rows.append([f"`{name}`", DESCRIPTIONS.get(name, "(not a ViCoS class)"),
                     "0" if metrics is None else str(metrics["num_images"]), *cells])
    return Table(caption=f"Test results by ViCoS configuration class at {tau} (per-image averaged)",
                 header=["Class", "Configuration", "Images", "P [%]", "R [%]", f"F1@{tau} [%]"], rows=rows)


def _percent(value: Any) -> str:
    return "-" if value is None or not np.isfinite(value) else f"{100.0 * float(value):.1f}"


def image_sizes(samples: Sequence[Any]) -> str:
    """The distinct image sizes of a set, most frequent first ("455x256 (40), 256x256 (35), ...")."""
    counts: dict[str, int] = {}
    for sample in samples:
        width, height = sample.read_image_size()
        counts[f"{width}x{height}"] = counts.get(f"{width}x{height}", 0) + 1
    ordered = sorted(counts.items(), key=lambda item: -item[1])
    return ", ".join(f"{size} ({count})" for size, count in ordered) if len(ordered) > 1 else ordered[0][0]


def flips_note(flips: int) -> str:
    """The report's words for the test-time flips (none: the plain network)."""
    return "" if flips == 1 else f"; fields averaged over {flips} test-time flips"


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
        f"**F1@20px = {100 * m['f1@20px']:.1f} %** (per-image averaged, at the images' native resolution: "
        f"{sections['image_size']}; threshold {sections['threshold']:.3f} chosen on training images"
        f"{flips_note(sections.get('test_time_flips', 1))}).",
        "",
        "## Metrics",
        "",
        ablation_table(sections["table_runs"]).render("markdown"),
        methods_table(sections["table_runs"]).render("markdown"),
        f"Rows: `test (native)` evaluates in the generated images' own pixels; `{sections['paper_row']}` maps "
        "them to the paper's evaluation resolution first (768 px against the demo's 256: a 20 px tolerance "
        "is then 3x stricter; under `short_side` every image keeps its aspect, the short side at 768); "
        "`train (native)` is a sample of the training images (the generalisation gap).",
        "",
        f"Best F1@20px over the threshold sweep on the test set (an oracle, not the headline): "
        f"{100 * m.get('best_f1@20px', float('nan')):.1f} % at s={m.get('best_f1_threshold@20px', float('nan')):.3f}.",
        "",
        *_configuration_section(sections["test_native"]),
        *_breakdown_section(sections["test_native"], sections.get("report_tags", ()), tag_table),
        *sections.get("shift_lines", []),
        "## Precision-recall (test, native resolution)",
        "",
        "![PR curve](pr_curve.png)",
        "",
        "## Overlay gallery (test)",
        "",
        "Green circles and arrows: labels; red dots and arrows: the detections at the threshold, with their scores.",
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
              f"time, model `{sections['model']}`, input {sections['channels']} at {sections['train_size']} "
              f"(resize `{sections['resize']}`).", "",
              f"Command: {sections.get('command', DEMO_COMMAND)}.", ""]
    if sections.get("detector") is not None:
        others = "".join(f"; with `localizer_kind={kind}` its own, {value:.3f}, picked the same way"
                         for kind, value in sections.get("kind_thresholds", {}).items())
        lines += [f"Detector: `{sections['detector']}`, these weights with the threshold above stored{others} "
                  f"(`python -m training.predict checkpoint={sections['detector']} input=PHOTOS`).", ""]
    return "\n".join(lines)


def _configuration_section(results: dict[str, Any]) -> list[str]:
    """Markdown lines of the test results by ViCoS configuration class, or a note that the
    data carries no ``configuration`` tag (simgen before v2)."""
    header = ["## By ViCoS configuration class (test, native resolution)", ""]
    if "configuration" not in results.get("by_tag", {}):
        return [*header, "The test set has no `configuration` tag (generated by a simgen that does not label it).",
                ""]
    return [*header, configuration_table(results).render("markdown")]


def _breakdown_section(results: dict[str, Any], tags: Sequence[str], tag_table) -> list[str]:
    """Markdown lines of the test results by simgen tag (crumple mode, visible corners, ...):
    where the detector fails, not just how often."""
    present = [tag for tag in tags if tag in results.get("by_tag", {}) and tag != "configuration"]
    if not present:
        return []
    return ["## Where it fails (test, native resolution)", "",
            tag_table({"test (native)": results}, tags=present).render("markdown")]


def check_inputs(cfg: DictConfig) -> None:
    """Everything the demo can check before it simulates for minutes: ``out``, the sizes,
    and ``train_overrides`` composed into the training config (a typo'd key, a batch size
    of 0 or a ``trainer.init_from`` that is not there fails now, not after generation)."""
    from hydra import compose
    from hydra.errors import HydraException

    from training.config_checks import check_train_config
    from training.models.flip_average import FLIP_SETS

    out = check_output_folder("out", cfg.out)
    gen = cfg.generation
    check_integer("generation.workers", gen.workers, 1)
    for split in ("train", "test"):
        check_integer(f"generation.{split}.n", gen[split].n, 1)
        check_integer(f"generation.{split}.seed", gen[split].seed, 0)
    check_integer("threads", cfg.threads, 1)
    check_integer("calibration_images", cfg.calibration_images, 1)
    check_choice("test_time_flips", cfg.test_time_flips, FLIP_SETS)
    check_positive_number("budget_minutes", cfg.get("budget_minutes"))
    if cfg.get("budget_minutes") is not None:
        check_positive_number("min_training_minutes", cfg.min_training_minutes, allow_none=False)
        check_positive_number("after_training_minutes", cfg.after_training_minutes, allow_none=False)
    overrides = [*cfg.train_overrides, f"synthetic_root={Path(cfg.data_root) / 'train'}", f"run_dir={out / 'train'}"]
    try:
        train_cfg = compose(config_name="train", overrides=overrides)
    except HydraException as err:
        raise InputError(f"train_overrides: {one_line(err)}") from None
    try:
        check_train_config(train_cfg, data=False)  # the data is generated first
    except InputError as err:
        raise InputError(f"train_overrides: {err}") from None


class TrainedRun(NamedTuple):
    """What :func:`train` leaves for the evaluation: the data, the checkpoint, the clock."""

    train_root: Path
    test_root: Path
    checkpoint: Path
    timings: dict[str, float]
    start: float


def run(cfg: DictConfig) -> dict[str, Any]:
    trained = train(cfg)
    return evaluate_checkpoint(cfg, trained.checkpoint, Path(cfg.out), trained.train_root, trained.test_root,
                               trained.timings, trained.start, detector_out=Path(cfg.out) / DETECTOR_FILE)


def train(cfg: DictConfig) -> TrainedRun:
    """Generate (or skip) the sets and train (or resume) the demo's model under ``cfg.out``."""
    check_inputs(cfg)
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    timings: dict[str, float] = {}
    start = time.monotonic()

    train_root, test_root, generation_seconds = generate_sets(cfg)
    timings["generation (when it ran)"] = generation_seconds
    if suite_enabled(cfg):
        t = time.monotonic()
        generate_suite(cfg)
        timings["shift-suite generation"] = time.monotonic() - t

    # Imported after generation (which runs in subprocesses) so that they cost nothing if it fails.
    import torch
    from hydra import compose

    from training.train import run as train_run

    torch.set_num_threads(int(cfg.threads))

    t = time.monotonic()
    run_dir = out / "train"
    train_cfg = compose(config_name="train", overrides=[*cfg.train_overrides, f"synthetic_root={train_root}",
                                                        f"run_dir={run_dir}"])
    train_cfg.trainer.max_minutes = training_minutes(cfg, train_cfg.trainer.max_minutes,
                                                     (time.monotonic() - start) / 60)
    train_run(train_cfg)
    timings["training (this invocation)"] = time.monotonic() - t
    return TrainedRun(train_root, test_root, run_dir / "last.pt", timings, start)


def training_minutes(cfg: DictConfig, configured: float | None, spent_minutes: float) -> float | None:
    """The training budget that keeps the whole demo inside ``cfg.budget_minutes``: what this
    invocation's generation (the shift suite's sets included) left, less
    ``after_training_minutes`` for the evaluation and the suite's scoring, never more than the
    training config's own ``trainer.max_minutes`` and never
    under ``min_training_minutes``. A machine that simulates slowly then trains for less
    instead of running past the budget (fit_to_budget ends the schedule inside it)."""
    budget = cfg.get("budget_minutes")
    if budget is None:
        return configured
    left = float(budget) - spent_minutes - float(cfg.after_training_minutes)
    minutes = max(float(cfg.min_training_minutes), left)
    if configured is not None and minutes >= float(configured):
        return configured
    note = "" if minutes == left else f" (the floor min_training_minutes; the demo will run past {budget} min)"
    print(f"[demo] generation took {spent_minutes:.1f} min: training gets {minutes:.1f} min{note} to keep the demo "
          f"inside budget_minutes={budget} with after_training_minutes={cfg.after_training_minutes}", flush=True)
    return minutes


def other_kind_thresholds(cfg: DictConfig, checkpoint: Path, state: dict[str, Any],
                          train_root: Path) -> dict[str, float]:
    """Thresholds picked on training images for the shipped LocNets the run was not decoded
    with (its gate kept), so ``localizer_kind=`` on the demo's detector file needs no
    threshold of its own: the lite LocNet's best is about twice locnet_v1's at the gate's
    strength 8, and at locnet_v1's it loses 1.6 points."""
    from training.inference import GraspPointDetector
    from training.localization import SHIPPED_LOCNETS

    node = (state.get("config") or {}).get("localizer") or {}
    if node.get("kind") not in SHIPPED_LOCNETS:
        return {}
    thresholds = {}
    for kind in SHIPPED_LOCNETS:
        if kind != node["kind"]:
            detector = GraspPointDetector.from_checkpoint(checkpoint, localizer=kind,
                                                          test_time_flips=int(cfg.test_time_flips))
            thresholds[kind], _ = calibrate_threshold(detector, train_root, int(cfg.calibration_images),
                                                      float(cfg.candidate_threshold))
    return thresholds


def evaluate_checkpoint(cfg: DictConfig, checkpoint: Path, out: Path, train_root: Path, test_root: Path,
                        timings: dict[str, float] | None = None, start: float | None = None,
                        detector_out: Path | None = None) -> dict[str, Any]:
    """Calibrate, evaluate and report one checkpoint into ``out`` (report.md, results.json,
    the PR curve, the gallery, the shift suite); returns the summary. The demo runs it on
    its trained run, a detector release on the file it ships. ``detector_out``: also write
    the checkpoint's weights there (float32) with the calibrated threshold stored."""
    from evaluation.evaluator import json_safe
    from evaluation.overlays import write_gallery
    from evaluation.plots import plot_pr_curve
    from training.checkpoint import load_checkpoint
    from training.data import TowelDataset
    from training.inference import GraspPointDetector

    out.mkdir(parents=True, exist_ok=True)
    timings = dict(timings or {})
    start = time.monotonic() if start is None else start
    t = time.monotonic()
    flips = int(cfg.test_time_flips)
    detector = GraspPointDetector.from_checkpoint(checkpoint, test_time_flips=flips)
    model = detector.model
    state = load_checkpoint(checkpoint)  # the run's step, time and config, for the report
    candidate = float(cfg.candidate_threshold)
    threshold, train_results = calibrate_threshold(detector, train_root, int(cfg.calibration_images), candidate)
    kind_thresholds: dict[str, float] = {}
    if detector_out is not None:
        from training.checkpoint import save_checkpoint

        kind_thresholds = other_kind_thresholds(cfg, checkpoint, state, train_root)
        save_checkpoint(detector_out, release_state(state, threshold, {"name": "demo", "source": str(checkpoint)},
                                                    half=False, kind_thresholds=kind_thresholds,
                                                    test_time_flips=flips))
    test_set = TowelDataset(test_root, split="all", with_targets=False, **detector_dataset_args(detector))
    native, predictions = evaluate_split(model, detector.localizer, test_set, "cpu", threshold, None, candidate)
    paper_scale, _ = evaluate_split(model, detector.localizer, test_set, "cpu", threshold, (768, 768), candidate,
                                    predictions=predictions)
    timings["evaluation"] = time.monotonic() - t

    paper_row = paper_scale_name(detector.resize)
    runs = {"test (native)": native, paper_row: paper_scale, "train (native)": train_results}
    atomic_write_bytes(out / "results.json", json.dumps(json_safe(runs), indent=1).encode())
    plot_pr_curve({"test (native)": native}, out / "pr_curve.png")
    write_gallery(test_set.samples, predictions, out / "gallery", count=int(cfg.gallery_images),
                  score_threshold=threshold)

    shift_lines: list[str] = []
    shift_summary: dict[str, Any] = {}
    if suite_enabled(cfg):
        t = time.monotonic()
        shift_results, shift_lines = run_suite(cfg, detector, threshold, {"train": train_root, "test": test_root},
                                               reused_results={"test": native}, out=out)
        shift_summary = {name: result.metrics.get("f1@20px") for name, result in shift_results.items()}
        timings["shift suite (scoring; generation when it ran)"] = time.monotonic() - t
    timings["total (this invocation)"] = time.monotonic() - start
    sections = {
        "test_native": native, "table_runs": runs, "num_test": len(test_set),
        "num_train": len(open_dataset(train_root)), "image_size": image_sizes(test_set.samples),
        "threshold": threshold, "test_time_flips": flips, "paper_row": paper_row, "resize": detector.resize,
        "timings": timings, "train_steps": int(state["step"]),
        "train_minutes": float(state.get("elapsed_seconds", 0.0)) / 60,
        "model": state["model_config"].get("encoder"), "channels": detector.channels,
        "train_size": "x".join(str(v) for v in detector.size),
        "report_tags": list(cfg.get("report_tags") or []), "shift_lines": shift_lines,
        "command": with_command_line_overrides(cfg.get("report_command") or DEMO_COMMAND),
        "detector": detector_out, "kind_thresholds": kind_thresholds,
    }
    atomic_write_bytes(out / "report.md", format_report(sections).encode())
    summary = {"f1@20px": native["metrics"]["f1@20px"], "f1@20px_768": paper_scale["metrics"]["f1@20px"],
               "train_f1@20px": train_results["metrics"]["f1@20px"], "threshold": threshold,
               "minutes": timings["total (this invocation)"] / 60, "shift_f1@20px": shift_summary}
    print(f"[demo] {json.dumps(summary)}\n[demo] report: {out / 'report.md'}")
    return summary


@hydra.main(version_base="1.3", config_path=config_path(), config_name="demo")
@reports("demo", DatasetError)
def main(cfg: DictConfig) -> None:
    OmegaConf.set_readonly(cfg, False)
    run(cfg)


def cli() -> None:
    """``python -m pipeline.demo`` and its console script (pyproject.toml [project.scripts])."""
    run_app("demo", main)


if __name__ == "__main__":
    cli()
