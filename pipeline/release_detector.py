"""``python -m pipeline.release_detector channels=rgbd|rgb``: train, score and ship a detector.

The demo's loop at a larger size (conf/release_detector.yaml: more simgen images, more
steps), then the release: the trained run's weights alone (no optimizer or RNG state),
stored as float16 so that a detector stays under the repository's 5 MiB file limit
(loading casts them back to float32), with the detection threshold picked on training
images, and an entry in the assets' registry (training.pretrained) with the file's SHA-256,
the input the model expects, how it was trained and what the shipped file itself scored
(the run is evaluated once, after the rounding) on the held-out set, per configuration
class and on the shift suite. The ONNX graph is not shipped: ``training.pretrained`` exports it from the
verified checkpoint on first use. ``GraspPointDetector.from_pretrained`` and
``training.predict`` read the result; docs/model_card.md describes it.

Every step resumes like the demo's (generation skips finished samples, training continues
from last.pt), so a build can span sessions; the release step only runs once training has
finished its schedule, so a half-trained model is never shipped.

``redecode=FILE`` releases the weights of an earlier detector file again instead of training:
its localizer node takes the recipe's current decoding (``experiment=cpu_demo``'s unit
directions; its own distance gate stays), the threshold is picked again with the flips, and
the new file is scored like a build; its registry entry keeps the old ``trained`` block.
Decoding improvements then reach ``from_pretrained`` without hours of retraining.
"""

from __future__ import annotations

import datetime
import json
from pathlib import Path
from typing import Any

import hydra
from omegaconf import DictConfig, OmegaConf

from dataset_contract import DatasetError
from dataset_contract.cli import InputError, reports, run_app
from dataset_contract.io import atomic_write_json
from dataset_contract.resources import config_path
from pipeline.demo import TrainedRun, evaluate_checkpoint, generate_sets, train
from pipeline.shift_suite import generate_suite, suite_enabled
from pipeline.stages import release_state


def configuration_f1(results: dict[str, Any], tau: str = "20px") -> dict[str, Any]:
    """F1 and image count per ViCoS configuration class of one evaluation's results."""
    groups = results.get("by_tag", {}).get("configuration", {})
    return {name: {"images": int(m["num_images"]), "f1": m.get(f"f1@{tau}")} for name, m in sorted(groups.items())}


def registry_entry(cfg: DictConfig, checkpoint: Path, state: dict[str, Any], results: dict[str, Any],
                   shift: dict[str, Any], threshold: float) -> dict[str, Any]:
    from training.pretrained import sha256_of

    native = results["test (native)"]
    metrics = native["metrics"]
    data = state["data"]
    return {
        "checkpoint": checkpoint.name, "sha256": sha256_of(checkpoint),
        "channels": data["channels"], "threshold": float(threshold), "test_time_flips": int(cfg.test_time_flips),
        "input": {"short_side": min(data["size"]), "resize": data.get("resize"),
                  "depth": "millimetres, (H, W) like the image" if data["channels"] == "rgbd" else None,
                  "depth_encoding": data.get("depth_encoding"), "max_depth_m": data.get("max_depth_m")},
        "encoder": state["model_config"].get("encoder"),
        "trained": trained_block(cfg, state),
        "metrics": {"test_images": int(metrics.get("num_images", 0)),
                    "test_f1@20px": metrics.get("f1@20px"), "test_precision@20px": metrics.get("precision@20px"),
                    "test_recall@20px": metrics.get("recall@20px"),
                    "train_f1@20px": results["train (native)"]["metrics"].get("f1@20px"),
                    "by_configuration": configuration_f1(native), "shift_suite_f1@20px": shift},
        "released": datetime.date.today().isoformat(),
    }


def trained_block(cfg: DictConfig, state: dict[str, Any]) -> dict[str, Any]:
    """How the weights were trained: this build's recipe, or (``redecode``) the entry of the
    file they come from, which records the build that trained them."""
    if cfg.get("redecode"):
        from training.pretrained import read_registry

        source = Path(cfg.redecode)
        for entry in read_registry(source.parent).values():
            if entry.get("checkpoint") == source.name:
                return {**entry["trained"], "redecoded_from": source.name}
        raise InputError(f"redecode={cfg.redecode}: no entry in {source.parent}/detectors.json names this file")
    return {"images": int(cfg.generation.train.n), "steps": int(state.get("step", 0)),
            "minutes": round(float(state.get("elapsed_seconds", 0.0)) / 60, 1),
            "data_overrides": [*cfg.generation.common_overrides, *cfg.generation.train.overrides],
            "train_overrides": list(cfg.train_overrides)}


def redecoded_run(cfg: DictConfig) -> TrainedRun:
    """The sets (generated or skipped, as for a build) and ``cfg.redecode``'s weights with the
    recipe's current localizer settings, written under ``cfg.out`` as the run to release."""
    import time

    from hydra import compose

    from training.checkpoint import CheckpointError, load_checkpoint, save_checkpoint

    source = Path(cfg.redecode)
    if not source.is_file():
        raise InputError(f"redecode={cfg.redecode} is not a file")
    try:
        state = load_checkpoint(source)
    except CheckpointError as err:
        raise InputError(f"redecode={cfg.redecode}: {err}") from None
    trained_block(cfg, state)  # the registry must know the file before anything is generated
    start = time.monotonic()
    train_root, test_root, _ = generate_sets(cfg)
    if suite_enabled(cfg):
        generate_suite(cfg)
    recipe = compose(config_name="train", overrides=list(cfg.train_overrides))
    config = json.loads(json.dumps(state.get("config") or {}))
    node = config.setdefault("localizer", {})
    node["unit_directions"] = bool(recipe.localizer.get("unit_directions", False))
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    checkpoint = out / "redecoded.pt"
    save_checkpoint(checkpoint, {**state, "config": config, "finished": True})
    return TrainedRun(train_root, test_root, checkpoint, {}, start)


def release(cfg: DictConfig, trained: TrainedRun) -> dict[str, Any]:
    """Write the shipped file from the finished run under ``cfg.out``, score that file (into
    ``cfg.out``: report.md, results.json, the shift suite) and enter it in the registry."""
    from training.checkpoint import load_checkpoint, save_checkpoint
    from training.pretrained import REGISTRY_FORMAT, read_registry, registry_path

    out, folder = Path(cfg.out), Path(cfg.release_dir)
    state = load_checkpoint(trained.checkpoint)
    if not state.get("finished"):
        planned = state.get("schedule_steps", state.get("total_steps"))
        raise InputError(f"{trained.checkpoint}: training has not finished its schedule (step "
                         f"{state.get('step')} of {planned}); rerun to continue it")
    checkpoint = folder / f"detector_{cfg.channels}_v{int(cfg.version)}.pt"
    release_info = {"name": cfg.channels, "version": int(cfg.version)}
    flips = int(cfg.test_time_flips)  # the threshold is picked with them, so the file runs them
    # The float16 file itself is scored, its threshold picked on training images; then the
    # threshold is stored with it, so the registry describes exactly what ships.
    run_threshold = float(((state.get("config") or {}).get("trainer") or {}).get("peak_threshold", 0.1))
    save_checkpoint(checkpoint, release_state(state, run_threshold, release_info, test_time_flips=flips))
    shipped = evaluate_checkpoint(cfg, checkpoint, out, trained.train_root, trained.test_root, trained.timings,
                                  trained.start)
    threshold = float(shipped["threshold"])
    save_checkpoint(checkpoint, release_state(state, threshold, release_info, test_time_flips=flips))
    results = json.loads((out / "results.json").read_text())
    shift = {name: f1 for name, f1 in (shipped.get("shift_f1@20px") or {}).items()}
    entry = registry_entry(cfg, checkpoint, state, results, shift, threshold)
    detectors = read_registry(folder)
    detectors[str(cfg.channels)] = entry
    atomic_write_json(registry_path(folder), {"format": REGISTRY_FORMAT, "detectors": dict(sorted(detectors.items()))})
    print(f"[release] {checkpoint} ({checkpoint.stat().st_size / 2**20:.2f} MiB), {registry_path(folder)}")
    return entry


def run(cfg: DictConfig) -> dict[str, Any]:
    if str(cfg.channels) not in ("rgb", "rgbd"):
        raise InputError(f"channels={cfg.channels}: must be rgb or rgbd")
    return release(cfg, redecoded_run(cfg) if cfg.get("redecode") else train(cfg))


@hydra.main(version_base="1.3", config_path=config_path(), config_name="release_detector")
@reports("release_detector", DatasetError)
def main(cfg: DictConfig) -> None:
    OmegaConf.set_readonly(cfg, False)
    run(cfg)


def cli() -> None:
    run_app("release_detector", main)


if __name__ == "__main__":
    cli()
