"""The shift suite: held-out synthetic test sets, each one axis away from the training data.

One held-out number says how well a model does on data like its training data; a robot
meets other data. Each set of the suite is generated with the demo's simgen overrides
plus a few of its own, which move exactly one axis (texture, towel size in the frame and
aspect, room furniture, hard light, folded towels, the Kinect V2 frame) and keep the
rest of the training distribution, so a drop in F1 names the axis that caused it. The
reference row, ``in_distribution``, is the training distribution with a new seed; each
set reports F1, P and R at 20 px and its F1 as a ratio of the reference's, passing at a
target ratio (the brief: 0.9).

``make demo`` generates its sets before training and scores them after it (conf/demo.yaml
``shift_suite``);
``python -m pipeline.shift_suite`` re-runs it on the model the demo already trained (same
config, same overrides: ``python -m pipeline.shift_suite shift_suite.n=20``). A set
whose generation or evaluation fails (an override simgen does not know yet, say) is
reported as failed with the error, and the other sets still run.
"""

from __future__ import annotations

import json
import math
import subprocess
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import hydra
from omegaconf import DictConfig, OmegaConf

from dataset_contract import DatasetError
from dataset_contract.cli import InputError, reports, run_app
from dataset_contract.io import atomic_write_bytes
from dataset_contract.resources import config_path
from pipeline.stages import calibrate_threshold, detector_dataset_args, generate

#: Results file of the suite, beside the demo's report.
SHIFT_SUITE_JSON = "shift_suite.json"
SHIFT_SUITE_MARKDOWN = "shift_suite.md"


@dataclass(frozen=True)
class ShiftSet:
    """One test set of the suite.

    ``overrides`` are simgen overrides added to the demo's common overrides; ``reuse``
    names a dataset the demo generates anyway (``test``: the unseen-texture test set)
    instead of generating another; ``n`` images from ``seed``. ``cost`` is the CPU an
    image costs relative to a training-distribution one: sets generate costliest first,
    so the longest does not start last."""

    name: str
    description: str = ""
    overrides: tuple[str, ...] = ()
    seed: int = 0
    n: int = 60
    reuse: str | None = None
    cost: float = 1.0


@dataclass
class ShiftResult:
    """What one set gave: metrics at the main tolerance, or why there are none."""

    name: str
    status: str  # "ok" | "failed"
    overrides: list[str]
    description: str = ""
    num_images: int = 0
    metrics: dict[str, float] = field(default_factory=dict)
    ratio: float = float("nan")
    passed: bool | None = None
    error: str = ""
    seconds: float = 0.0
    reused: str | None = None  # the demo dataset scored instead of a generated one

    def as_json(self) -> dict[str, Any]:
        return {"status": self.status, "description": self.description, "overrides": self.overrides,
                "reused": self.reused,
                "num_images": self.num_images, **self.metrics, "ratio_to_reference": _finite_or_none(self.ratio),
                "pass": self.passed, "error": self.error, "seconds": self.seconds}


def shift_sets_from_config(node: Mapping[str, Any]) -> list[ShiftSet]:
    """The suite's sets from conf/demo.yaml's ``shift_suite`` node, in config order."""
    default_n = int(node.get("n", 60))
    sets = []
    for name, spec in (node.get("sets") or {}).items():
        spec = dict(spec or {})
        unknown = set(spec) - {"description", "overrides", "seed", "n", "reuse", "cost"}
        if unknown:
            raise ValueError(f"config key 'shift_suite.sets.{name}.{sorted(unknown)[0]}' is unknown; expected "
                             "description, overrides, seed, n, reuse or cost")
        sets.append(ShiftSet(name=str(name), description=str(spec.get("description", "")),
                             overrides=tuple(str(o) for o in spec.get("overrides") or ()),
                             seed=int(spec.get("seed", 0)), n=int(spec.get("n", default_n)),
                             reuse=spec.get("reuse"), cost=float(spec.get("cost", 1.0))))
    reference = node.get("reference")
    if reference is not None and reference not in {s.name for s in sets}:
        raise ValueError(f"shift_suite.reference={reference!r} is not one of the sets {[s.name for s in sets]}")
    return sets


def run_generation(out: Path, n: int, seed: int, workers: int, overrides: Sequence[str]) -> tuple[Path, float]:
    """simgen for one set, with its error output kept for the report when it fails."""

    return generate(out, n, seed, workers, overrides, capture_errors=True)


def generate_sets(sets: Sequence[ShiftSet], roots: Mapping[str, Path], common_overrides: Sequence[str], workers: int,
                  generate_set: Callable[..., tuple[Path, float]] = run_generation
                  ) -> dict[str, tuple[Path, float] | BaseException]:
    """Every set that is not reused, ``workers`` sets at a time with one simgen worker each
    and the costliest (``n`` x ``cost``) first: a set of a few dozen images is a handful of
    simulated towels, and two workers on one set spend much of it waiting on the last
    towel. Returns, by set name, (root, seconds) or the exception its generation raised."""
    from concurrent.futures import ThreadPoolExecutor

    own = sorted((shift for shift in sets if shift.reuse is None), key=lambda shift: -shift.n * shift.cost)
    with ThreadPoolExecutor(max_workers=max(1, int(workers))) as pool:
        futures = {shift.name: pool.submit(generate_set, roots[shift.name], shift.n, shift.seed, 1,
                                           [*common_overrides, *shift.overrides]) for shift in own}
    return {name: future.exception() or future.result() for name, future in futures.items()}


def evaluate_shift_sets(sets: Sequence[ShiftSet], roots: Mapping[str, Path], detector: Any, threshold: float,
                        candidate_threshold: float, common_overrides: Sequence[str], workers: int,
                        reference: str | None, target_ratio: float, tau: str = "20px",
                        reused_results: Mapping[str, Mapping[str, Any]] | None = None,
                        reused_overrides: Mapping[str, Sequence[str]] | None = None,
                        generate_set: Callable[..., tuple[Path, float]] = run_generation,
                        log: Callable[[str], None] = print) -> dict[str, ShiftResult]:
    """Generate (or reuse) and evaluate every set; never raises for one set's failure.

    ``roots`` maps dataset names a set may ``reuse`` to their roots (``test``); their
    results, when already computed, come in ``reused_results`` and are not recomputed, and
    the overrides they were generated with in ``reused_overrides`` (for the report).
    ``roots`` also gives, under a set's own name, where that set is generated. Each set
    is evaluated in its own pixels (native resolution) at ``threshold`` (chosen on
    training images), and its F1 is divided by the reference set's. A set's ``seconds``
    are its evaluation plus its generation's own wall time (sets generate side by side)."""
    results: dict[str, ShiftResult] = {}
    generated = generate_sets(sets, roots, common_overrides, workers, generate_set)
    for shift in sets:
        start = time.monotonic()
        generation_seconds = 0.0
        result = ShiftResult(name=shift.name, status="failed", overrides=list(shift.overrides),
                             description=shift.description)
        try:
            if shift.reuse is not None:
                if shift.reuse not in roots:
                    raise ValueError(f"reuse={shift.reuse!r} names no dataset of the demo (have {sorted(roots)})")
                root = roots[shift.reuse]
                evaluated = (reused_results or {}).get(shift.reuse)
                result.reused = shift.reuse
                result.overrides = list((reused_overrides or {}).get(shift.reuse, ()))
            else:
                outcome = generated[shift.name]
                if isinstance(outcome, BaseException):
                    raise outcome
                root, generation_seconds = outcome
                generation_seconds = generation_seconds if math.isfinite(generation_seconds) else 0.0
                evaluated = None
            if evaluated is None:
                evaluated = evaluate_root(detector, root, threshold, candidate_threshold)
            result.metrics = {key: float(evaluated["metrics"][key]) for key in _metric_keys(tau)}
            result.num_images = int(evaluated["meta"]["num_images"])
            result.status = "ok"
        except Exception as error:  # one bad set (an override simgen lacks, no images) must not stop the suite
            result.error = _describe(error)
            log(f"[shift_suite] {shift.name}: failed: {headline(result.error)}")
        result.seconds = time.monotonic() - start + generation_seconds
        results[shift.name] = result
    apply_reference(results, reference, target_ratio, tau)
    return results


def evaluate_root(detector: Any, root: Path, threshold: float, candidate_threshold: float,
                  batch_size: int = 8) -> dict[str, Any]:
    """The evaluation package's results for every image of a dataset root, in the images'
    own pixels, predicted by the detector's model at ``candidate_threshold`` and scored at
    ``threshold``."""
    from evaluation import evaluate_predictions
    from training.data import TowelDataset
    from training.inference import predict_dataset

    dataset = TowelDataset(root, split="all", with_targets=False, **detector_dataset_args(detector))
    predictions = predict_dataset(detector.model, detector.localizer, dataset, detector.device,
                                  batch_size=batch_size, threshold=candidate_threshold)
    return evaluate_predictions(dataset.samples, predictions, eval_size=None, score_threshold=threshold,
                                breakdown_tags=None, eval_resize=detector.resize)


def apply_reference(results: dict[str, ShiftResult], reference: str | None, target_ratio: float,
                    tau: str = "20px") -> None:
    """Fill each set's ratio to the reference's F1 and its pass mark (ratio >= target)."""
    base = results.get(reference) if reference else None
    base_f1 = base.metrics.get(f"f1@{tau}", float("nan")) if base is not None and base.status == "ok" else float("nan")
    for result in results.values():
        f1 = result.metrics.get(f"f1@{tau}", float("nan"))
        if result.status != "ok" or not math.isfinite(base_f1) or base_f1 <= 0:
            result.ratio, result.passed = float("nan"), None
            continue
        result.ratio = f1 / base_f1
        result.passed = bool(result.ratio >= target_ratio)


def shift_table(results: Mapping[str, ShiftResult], reference: str | None, target_ratio: float, tau: str = "20px"):
    """The suite as an evaluation.tables.Table (Markdown/CSV/LaTeX via ``render``).

    Ratios carry three decimals: at two, a set at 0.898 read "0.90 | >= 0.90 | fail"."""
    from evaluation.tables import Table

    rows = []
    for name, result in results.items():
        if result.status != "ok":
            rows.append([name, "-", "-", "-", "-", "-", "-", f"not run: {_cell(headline(result.error))}"])
            continue
        m = result.metrics
        verdict = "reference" if name == reference else ("-" if result.passed is None else
                                                         "pass" if result.passed else "fail")
        rows.append([name, str(result.num_images), _pct(m.get(f"precision@{tau}")), _pct(m.get(f"recall@{tau}")),
                     _pct(m.get(f"f1@{tau}")), "-" if not math.isfinite(result.ratio) else f"{result.ratio:.3f}",
                     f">= {target_ratio:.2f}", verdict])
    return Table(caption=f"Shift suite at {tau} (per-image averaged, native resolution; ratio = F1 / F1 of "
                         f"{reference or 'the reference'})",
                 header=["Set", "Images", "P [%]", "R [%]", f"F1@{tau} [%]", "Ratio", "Target", "Result"], rows=rows)


def shift_section(results: Mapping[str, ShiftResult], sets: Sequence[ShiftSet], reference: str | None,
                  target_ratio: float, tau: str = "20px") -> list[str]:
    """Markdown lines of the suite for the demo report: the table, then what each set moves."""
    lines = ["## Shift suite (held-out sets, one axis each away from training)", "",
             shift_table(results, reference, target_ratio, tau).render("markdown"),
             "What each set changes (simgen overrides added to the demo's common ones):", ""]
    by_name = {s.name: s for s in sets}
    for name, result in results.items():
        shift = by_name.get(name)
        what = shift.description if shift is not None and shift.description else ""
        moved = ", ".join(f"`{o}`" for o in result.overrides) or "no overrides"
        if result.reused:
            moved = f"scored on the demo's `{result.reused}` set: {moved}"
        lines.append(f"* `{name}`: {what}{' ' if what else ''}({moved})")
    lines.append("")
    failed = [r for r in results.values() if r.status != "ok"]
    if failed:
        lines += ["Sets that did not run, and why (the end of the error):", ""]
        for result in failed:
            tail = "\n".join(result.error.strip().splitlines()[-6:])
            lines += [f"* `{result.name}`:", "", "```", tail, "```", ""]
    return lines


def write_shift_suite(out: Path, results: Mapping[str, ShiftResult], sets: Sequence[ShiftSet],
                      reference: str | None, target_ratio: float, threshold: float, tau: str = "20px",
                      common_overrides: Sequence[str] = ()) -> Path:
    """shift_suite.json (every number, per set) and shift_suite.md (the section alone)."""
    payload = {"format": "towelgrasp-shift-suite/1", "reference": reference, "target_ratio": target_ratio,
               "tau": tau, "score_threshold": threshold, "eval_resolution": "native",
               "common_overrides": list(common_overrides),
               "sets": {name: result.as_json() for name, result in results.items()}}
    path = out / SHIFT_SUITE_JSON
    atomic_write_bytes(path, json.dumps(payload, indent=1).encode())
    markdown = "\n".join(["# towelgrasp shift suite", "", *shift_section(results, sets, reference, target_ratio,
                                                                          tau)])
    atomic_write_bytes(out / SHIFT_SUITE_MARKDOWN, markdown.encode())
    return path


def suite_enabled(cfg: DictConfig) -> bool:
    """Whether the config asks for the suite (``shift_suite.enabled``, on unless set false)."""
    return cfg.get("shift_suite") is not None and bool(cfg.shift_suite.get("enabled", True))


def suite_sets(cfg: DictConfig) -> tuple[list[ShiftSet], dict[str, Path]]:
    """The suite's sets from the demo config, and where each set it generates itself lives."""
    sets = shift_sets_from_config(OmegaConf.to_container(cfg.shift_suite, resolve=True))
    return sets, {s.name: Path(cfg.data_root) / "shift" / s.name for s in sets if s.reuse is None}


def generate_suite(cfg: DictConfig) -> dict[str, tuple[Path, float] | BaseException]:
    """Generate (or skip) the sets the suite makes itself, before there is a model to score.
    The demo calls this before training, so that its training budget is what all of its
    generation left: generated after training, the sets took 4-5 minutes that the budget
    could only guess (a fixed reserve), and a slow machine ran the demo past its 30 minutes.
    A set that fails here is generated again, and reported failed, when the suite runs."""
    sets, roots = suite_sets(cfg)
    return generate_sets(sets, roots, list(cfg.generation.common_overrides), int(cfg.generation.workers))


def run_suite(cfg: DictConfig, detector: Any, threshold: float, roots: Mapping[str, Path],
              reused_results: Mapping[str, Mapping[str, Any]] | None = None, out: Path | None = None
              ) -> tuple[dict[str, ShiftResult], list[str]]:
    """The whole suite from the demo config: (results by set, report lines); writes the
    JSON and Markdown files under ``out`` (default ``cfg.out``)."""
    sets, own_roots = suite_sets(cfg)
    out = Path(out or cfg.out)
    all_roots = {**roots, **own_roots}
    reference, target = cfg.shift_suite.get("reference"), float(cfg.shift_suite.get("target_ratio", 0.9))
    common = list(cfg.generation.common_overrides)
    demo_sets = {name: list(cfg.generation[name].overrides) for name in roots if name in cfg.generation}
    results = evaluate_shift_sets(sets, all_roots, detector, threshold, float(cfg.candidate_threshold), common,
                                  int(cfg.generation.workers), reference, target, reused_results=reused_results,
                                  reused_overrides=demo_sets)
    write_shift_suite(out, results, sets, reference, target, threshold, common_overrides=common)
    return results, shift_section(results, sets, reference, target)


def run(cfg: DictConfig) -> dict[str, Any]:
    """``python -m pipeline.shift_suite``: the suite on the model ``make demo`` trained
    (``out``/train/last.pt), with the demo's threshold rule (best F1 on training images)
    and its test-time flips."""
    from training.inference import GraspPointDetector

    out = Path(cfg.out)
    checkpoint = out / "train" / "last.pt"
    if not checkpoint.is_file():
        raise InputError(f"out={cfg.out}: no demo model at {checkpoint}; run make demo (or python -m pipeline.demo "
                         f"out={cfg.out}) first")
    train_root, test_root = Path(cfg.data_root) / "train", Path(cfg.data_root) / "test"
    if not train_root.is_dir():
        raise InputError(f"out={cfg.out}: the demo's training set {train_root} is not there (threshold calibration "
                         "needs it)")
    detector = GraspPointDetector.from_checkpoint(checkpoint, test_time_flips=int(cfg.test_time_flips))
    threshold, _ = calibrate_threshold(detector, train_root, int(cfg.calibration_images),
                                       float(cfg.candidate_threshold))
    results, _ = run_suite(cfg, detector, threshold, {"train": train_root, "test": test_root})
    summary = {name: result.as_json() for name, result in results.items()}
    print(json.dumps({name: {k: v for k, v in r.items() if k in ("status", "f1@20px", "ratio_to_reference", "pass")}
                      for name, r in summary.items()}, indent=1))
    print(f"[shift_suite] {out / SHIFT_SUITE_MARKDOWN}")
    return summary


def headline(error: str) -> str:
    """The line of an error text that says what went wrong (simgen's stderr ends with
    Hydra's HYDRA_FULL_ERROR hint and may hold progress bars and warnings before it)."""
    lines = [line.strip() for line in error.strip().splitlines()
             if line.strip() and not line.strip().startswith("Set the environment variable HYDRA_FULL_ERROR")]
    for line in reversed(lines):
        if any(word in line for word in ("Error", "error", "Could not", "Exception")):
            return line
    return lines[-1] if lines else "failed"


def _metric_keys(tau: str) -> tuple[str, ...]:
    return (f"f1@{tau}", f"precision@{tau}", f"recall@{tau}")


def _describe(error: BaseException) -> str:
    """An error as text for the report: simgen's own error output when a run failed."""
    if isinstance(error, subprocess.CalledProcessError):
        detail = (error.stderr or "").strip() if isinstance(error.stderr, str) else ""
        return detail or f"simgen exited with status {error.returncode}"
    return f"{type(error).__name__}: {error}"


def _finite_or_none(value: float) -> float | None:
    return float(value) if isinstance(value, float | int) and math.isfinite(value) else None


def _pct(value: Any) -> str:
    return "-" if value is None or not math.isfinite(float(value)) else f"{100.0 * float(value):.1f}"


def _cell(text: str, limit: int = 90) -> str:
    """Error text fit for a Markdown table cell (no pipes, one line, bounded)."""
    text = text.replace("|", "/").replace("`", "'").strip()
    return text if len(text) <= limit else text[: limit - 3] + "..."


@hydra.main(version_base="1.3", config_path=config_path(), config_name="demo")
@reports("shift_suite", DatasetError)
def main(cfg: DictConfig) -> None:
    OmegaConf.set_readonly(cfg, False)
    run(cfg)


def cli() -> None:
    """``python -m pipeline.shift_suite`` and its console script (pyproject.toml [project.scripts])."""
    run_app("shift_suite", main, help_config="shift_suite")


if __name__ == "__main__":
    cli()
