"""Checks of a composed training config that run before anything is built or written.

``python -m training`` (and ``pipeline.demo`` for its ``train_overrides``) calls
:func:`check_train_config` first: a bad value is one line naming the key
(:class:`dataset_contract.cli.InputError`), and no dataset cache, run folder or log is
created. Only a checkpoint that the run would load is opened (memory-mapped, safely).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from dataset_contract.cli import InputError, check_folder, check_integer, check_positive_number
from dataset_contract.depth import CHANNEL_MODES

LAST = "last.pt"  # training.train.LAST, without importing torch
_SINGLE_INTERPOLATION = re.compile(r"^\$\{([A-Za-z_][\w.]*)\}$")


def check_trainer_settings(trainer: Any) -> None:
    """The loop's numbers: positive epochs and batch size, sensible step counts and budget."""
    check_integer("trainer.epochs", trainer.get("epochs"), 1)
    check_integer("trainer.batch_size", trainer.get("batch_size"), 1)
    check_integer("trainer.num_workers", trainer.get("num_workers", 0), 0)
    check_integer("trainer.validate_every_epochs", trainer.get("validate_every_epochs", 1), 1)
    check_integer("trainer.checkpoint_every_steps", trainer.get("checkpoint_every_steps", 0), 0)
    if trainer.get("max_steps") is not None:
        check_integer("trainer.max_steps", trainer.get("max_steps"), 1)
    check_positive_number("trainer.max_minutes", trainer.get("max_minutes"))
    resume = trainer.get("resume", "auto")
    if resume not in ("auto", True, False):
        raise InputError(f"trainer.resume must be auto, true or false, got {resume!r}")


def user_key(node: Any, key: str, full_key: str) -> str:
    """The key a user sets for ``node[key]``: the top-level key it interpolates
    (``data.train.root: ${synthetic_root}`` -> ``synthetic_root``), else ``full_key``."""
    from omegaconf import DictConfig, OmegaConf

    raw = OmegaConf.to_container(node, resolve=False).get(key) if isinstance(node, DictConfig) else None
    match = _SINGLE_INTERPOLATION.match(raw) if isinstance(raw, str) else None
    return match.group(1) if match else full_key


def check_channels(cfg: Any) -> None:
    """``data.channels`` and ``model.in_channels`` agree (an RGB model cannot read RGB-D input)."""
    channels = cfg.data.get("channels")
    if channels not in CHANNEL_MODES:
        raise InputError(f"data.channels must be rgb or rgbd, got {channels!r}")
    in_channels = cfg.model.get("in_channels") if cfg.get("model") is not None else None
    if in_channels is not None and in_channels != CHANNEL_MODES[channels]:
        raise InputError(f"data.channels={channels} gives {CHANNEL_MODES[channels]} input channels but "
                         f"model.in_channels={in_channels}; set both (rgb <-> 3, rgbd <-> 4)")


def check_data_roots(cfg: Any) -> None:
    """The training (and validation) dataset folders exist."""
    for split in ("train", "val"):
        node = cfg.data.get(split)
        if node is None or node.get("root") is None:
            continue
        key = user_key(node, "root", f"data.{split}.root")
        check_folder(key, node.root, what=f"dataset folder (data.{split}.root)" if key != f"data.{split}.root"
                     else "dataset folder")


def checkpoint_to_load(cfg: Any) -> tuple[str, Path] | None:
    """(key, path) of the checkpoint the run starts from: run_dir/last.pt when it resumes,
    trainer.init_from when it starts fresh from given weights, else None."""
    trainer = cfg.trainer
    last = Path(str(cfg.run_dir)) / LAST
    resume = trainer.get("resume", "auto")
    if resume is True and not last.is_file():
        raise InputError(f"trainer.resume=true but there is no checkpoint to resume from: {last} not found "
                         f"(run_dir={cfg.run_dir})")
    if resume in ("auto", True) and last.is_file():
        return "run_dir", last
    init_from = trainer.get("init_from")
    if init_from:
        return "trainer.init_from", Path(str(init_from))
    return None


def check_checkpoint(key: str, path: Path) -> None:
    """The checkpoint exists and reads safely (tensors memory-mapped, nothing kept)."""
    if not path.is_file():
        problem = "is a folder, not a checkpoint file" if path.is_dir() else "checkpoint file not found"
        raise InputError(f"{key}={path}: {problem}")
    from training.checkpoint import CheckpointError, load_checkpoint

    resuming = key == "run_dir"
    try:
        load_checkpoint(path, mmap=True, require_resume_state=resuming)
    except CheckpointError as err:
        if resuming:
            raise InputError(f"cannot resume from {path}: {err.problem} (trainer.resume=false starts over, "
                             "or use another run_dir)") from None
        raise InputError(f"{key}={path}: {err.problem}") from None


def check_heatmap_loss(cfg: Any) -> None:
    """The focal loss counts a pixel as a corner only where its target is exactly 1, which
    full-resolution Gaussians at sub-pixel centres never are: without centre_on_pixel it
    would train on negatives alone and learn "no corner anywhere" without a word."""
    loss, method = cfg.get("loss") or {}, cfg.get("method") or {}
    if "heatmap_loss" in loss:
        from training.methods.keypoints import check_heatmap_term

        try:
            check_heatmap_term(loss.heatmap_loss)
        except ValueError as err:
            raise InputError(str(err)) from None
    if loss.get("heatmap_loss") == "focal" and "centre_on_pixel" in method and not method.get("centre_on_pixel"):
        raise InputError("loss.heatmap_loss=focal needs method.centre_on_pixel=true (the focal loss's positives are "
                         "the pixels whose target is exactly 1)")


def check_train_config(cfg: Any, data: bool = True) -> None:
    """Every check above; ``data=False`` skips the dataset folders (pipeline.demo checks its
    overrides before generating the data)."""
    check_trainer_settings(cfg.trainer)
    check_channels(cfg)
    check_heatmap_loss(cfg)
    if data:
        check_data_roots(cfg)
    found = checkpoint_to_load(cfg)
    if found is not None:
        check_checkpoint(*found)
