"""Steps that the demo, the shift suite, the method comparison and the table reproductions
share: generate a simgen set once, read a dataset the way a detector was trained, score a
split, and pick the detection threshold on training images (never on a test set).
"""

from __future__ import annotations

import hashlib
import json
import os
import shlex
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from dataset_contract.io import atomic_write_json
from dataset_contract.resources import config_dir

DONE_MARKER = ".demo_generation.json"


def with_command_line_overrides(command: str) -> str:
    """``command`` (how a report says it was made) followed by the Hydra overrides this process
    was started with that ``command`` does not already name: a report made with another budget
    or fewer methods must not read as the default run's. Outside a Hydra app: ``command``."""
    from hydra.core.hydra_config import HydraConfig

    overrides = list(HydraConfig.get().overrides.task) if HydraConfig.initialized() else []
    named = {word.strip("`'\"(),;") for word in command.split()}  # whole words: budget_minutes=1 is not =15
    extra = [shlex.quote(o) for o in overrides if o not in named]
    return f"{command}, with the overrides `{' '.join(extra)}`" if extra else command


def generator_identity() -> dict[str, str]:
    """What decides a set's content besides the request: simgen's version and the configs its
    groups come from. A marker written under another version or other configs is not trusted:
    simgen then runs, and either resumes (nothing changed for it) or refuses the folder."""
    from simgen.version import GENERATOR_VERSION

    root = config_dir()
    digest = hashlib.sha256()
    for file in sorted(root.rglob("*.yaml")):
        digest.update(file.relative_to(root).as_posix().encode() + b"\0" + file.read_bytes())
    return {"generator_version": GENERATOR_VERSION, "configs_sha256": digest.hexdigest()[:16]}


def generate(out: Path, n: int, seed: int, workers: int, overrides: Sequence[str],
             capture_errors: bool = False) -> tuple[Path, float]:
    """Run ``python -m simgen`` unless this exact request already finished under this
    generator and these configs (marker file, see :func:`generator_identity`); returns
    (dataset root, wall seconds the generation took when it ran).

    simgen itself resumes an interrupted run (finished samples are skipped). With
    ``capture_errors`` simgen's stderr is collected (and echoed afterwards), so that a
    failure (subprocess.CalledProcessError) carries the message the report shows."""
    request = {"n": n, "seed": seed, "overrides": list(overrides), **generator_identity()}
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
    if capture_errors:
        finished = subprocess.run(command, env=env, stderr=subprocess.PIPE, text=True)
        sys.stderr.write(finished.stderr[-20000:])
        if finished.returncode != 0:
            raise subprocess.CalledProcessError(finished.returncode, command, stderr=finished.stderr[-4000:])
    else:
        subprocess.run(command, check=True, env=env)
    seconds = time.monotonic() - start
    atomic_write_json(marker, {**request, "wall_seconds": seconds})
    return out, seconds


def generated_set_identity(root: Path) -> dict[str, Any] | None:
    """The request and generator identity a set was made with by :func:`generate` (its
    marker, without the timing), or None for a set made some other way. A run that records
    it can tell the set it was trained on from a set regenerated in the same folder."""
    marker = Path(root) / DONE_MARKER
    if not marker.is_file():
        return None
    recorded = json.loads(marker.read_text())
    recorded.pop("wall_seconds", None)
    return recorded


#: Checkpoint entries a detector file keeps: enough to rebuild, preprocess and decode.
KEPT_KEYS = ("model_config", "model", "data", "method", "step", "total_steps", "elapsed_seconds", "finished")


def release_state(state: dict[str, Any], threshold: float, release: dict[str, Any],
                  half: bool = True, kind_thresholds: dict[str, float] | None = None,
                  test_time_flips: int = 1) -> dict[str, Any]:
    """A training checkpoint cut to the weights and what inference needs, with ``threshold``
    as the run's peak threshold (what ``from_checkpoint`` and ``training.predict`` use when
    none is given). ``kind_thresholds``: thresholds picked the same way with other localizer
    kinds, which ``from_checkpoint(localizer=kind)`` uses instead. ``half`` rounds floating
    weights to float16, which halves a shipped file; integer buffers stay exact. The demo
    keeps float32, so its detector file scores exactly what its report says.
    ``test_time_flips``: the flips the thresholds were picked with, which the file then
    runs by default (``inference.test_time_flips``)."""
    config = json.loads(json.dumps(state.get("config") or {}))
    config.setdefault("trainer", {})["peak_threshold"] = float(threshold)
    config.setdefault("inference", {})["test_time_flips"] = int(test_time_flips)
    if kind_thresholds:
        config["trainer"]["kind_thresholds"] = {kind: float(value) for kind, value in kind_thresholds.items()}
    kept = {key: state[key] for key in KEPT_KEYS if key in state}
    if half:
        kept["model"] = {name: half_precision(value) for name, value in state["model"].items()}
    return {**kept, "config": config, "release": {**release, "weights": "float16" if half else "float32"}}


def half_precision(value: Any) -> Any:
    import torch

    return value.half() if isinstance(value, torch.Tensor) and value.is_floating_point() else value


def detector_dataset_args(detector: Any) -> dict[str, Any]:
    """TowelDataset arguments that reproduce a detector's preprocessing (size, resize,
    channels, depth encoding), so datasets are read as the checkpoint was trained."""
    return {"size": detector.size, "resize": detector.resize, "channels": detector.channels,
            "max_depth_m": detector.max_depth_m, "depth_encoding": detector.depth_encoding}


def choose_threshold(results: dict[str, Any], tau_name: str) -> float:
    """The score threshold of the best per-image F1 on the calibration (training) images."""
    threshold = results["metrics"].get(f"best_f1_threshold@{tau_name}")
    return float(threshold) if threshold is not None and np.isfinite(threshold) else 0.1


def evaluate_split(model, localizer, dataset, device: str, threshold: float, eval_size, candidate_threshold: float,
                   batch_size: int = 8, eval_resize: str | None = None,
                   predictions: dict | None = None) -> tuple[dict[str, Any], dict]:
    """(results dict, predictions) of one dataset at one evaluation resolution
    (``eval_resize``: how images reach ``eval_size``; default the dataset's resize mode).

    Pass the ``predictions`` of an earlier call to score them again (another threshold or
    resolution) without running the network a second time."""
    from evaluation import evaluate_predictions
    from training.inference import predict_dataset

    if predictions is None:
        predictions = predict_dataset(model, localizer, dataset, device, batch_size=batch_size,
                                      threshold=candidate_threshold)
    results = evaluate_predictions(dataset.samples, predictions, eval_size=eval_size, score_threshold=threshold,
                                   breakdown_tags=None, eval_resize=eval_resize or dataset.resize)
    return results, predictions


def calibrate_threshold(detector, train_root: Path, images: int,
                        candidate_threshold: float) -> tuple[float, dict[str, Any]]:
    """(threshold, results at it) from the first ``images`` training images: the score of
    the best per-image F1@20px there, so the test sets never choose their own threshold."""
    from training.data import TowelDataset

    calibration = TowelDataset(train_root, split="all", limit=images, with_targets=False,
                               **detector_dataset_args(detector))
    # detector.method decodes any method (CeDiRNet's wraps its localizer); the threshold is
    # that method's score (LocNet heatmap, sigmoid heatmap or box score).
    results, predictions = evaluate_split(detector.model, detector.method, calibration, "cpu",
                                          candidate_threshold, None, candidate_threshold)
    threshold = choose_threshold(results, "20px")
    results, _ = evaluate_split(detector.model, detector.method, calibration, "cpu", threshold, None,
                                candidate_threshold, predictions=predictions)
    return threshold, results


class Calibration(NamedTuple):
    """What :func:`calibrate_decoding` picked on the training images."""

    threshold: float
    results: dict[str, Any]          # the calibration images' results at the threshold
    peak_window: int | None          # None: the method's own window
    f1_by_window: dict[int, float]   # the best F1@20px each tried window reached


def calibrate_decoding(detector, train_root: Path, images: int, candidate_threshold: float,
                       peak_windows: Sequence[int] = ()) -> Calibration:
    """The threshold, and the peak window, picked together on the first ``images``
    training images: for each of ``peak_windows`` (the side of the local-maximum window in
    the method's output pixels) the best threshold, and then the window whose best F1@20px is
    highest (the first of equal ones). The detector keeps the chosen window.

    Why the window is calibrated too: a corner whose heatmap blob has two local maxima
    inside the 20 px match tolerance gives one hit and one false detection, and how far apart
    such maxima sit depends on the method's output (CenterNet's published 3x3 cells are 12 px
    at stride 4). No ``peak_windows``: the method's own window."""
    if not peak_windows:
        threshold, results = calibrate_threshold(detector, train_root, images, candidate_threshold)
        return Calibration(threshold, results, None, {})
    options = getattr(detector.method, "peak_options", None)
    if options is None:
        raise ValueError(f"{type(detector.method).__name__} does not decode heatmap peaks, so it has no peak "
                         "window to calibrate")
    tried: dict[int, tuple[float, dict[str, Any]]] = {}
    for window in peak_windows:
        options["window"] = int(window)
        threshold, results = calibrate_threshold(detector, train_root, images, candidate_threshold)
        tried[int(window)] = (threshold, results)
    f1 = {window: float(results["metrics"].get("f1@20px") or 0.0) for window, (_, results) in tried.items()}
    best = max(f1, key=f1.get)  # max keeps the first of equal ones
    options["window"] = best
    return Calibration(tried[best][0], tried[best][1], best, f1)
