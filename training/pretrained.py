"""The detectors towelgrasp ships: a registry in assets/detectors.json, files checked by SHA-256.

A shipped detector is a weights-only checkpoint (no optimizer or RNG state, float16
weights; read with ``weights_only=True`` like every towelgrasp checkpoint) in the assets
folder (``towelgrasp_assets`` in a wheel). The registry names each by what it needs as
input, ``rgb`` or ``rgbd``, and records the file's SHA-256, the detection threshold picked
on training images, and how the model was trained and scored (docs/model_card.md). A file
whose digest differs (a partial download, a Git LFS pointer, a hand edit) is refused: a
corrupted detector would otherwise load and quietly find nothing.

The ONNX graph is derived, not shipped (it would double the download): the first
``backend="onnx"`` use exports it from the verified checkpoint into the user's cache,
under a name that carries the checkpoint's digest, so a new release never meets a stale
graph.

``pipeline.release_detector`` writes the files and the registry entry.
"""

from __future__ import annotations

import hashlib
import json
import os
from functools import cache
from pathlib import Path
from typing import Any

from dataset_contract.resources import assets_dir

REGISTRY = "detectors.json"
REGISTRY_FORMAT = "towelgrasp-detectors/1"
#: ``checkpoint=pretrained`` in training.predict: the RGB-D detector when every input has depth.
NAMES = ("rgb", "rgbd")


class PretrainedError(RuntimeError):
    """A shipped detector that is not there or not intact; the message names the file."""


def registry_path(folder: str | Path | None = None) -> Path:
    return Path(folder or assets_dir()) / REGISTRY


def read_registry(folder: str | Path | None = None) -> dict[str, Any]:
    """The registry's ``detectors`` mapping (empty when this installation ships none)."""
    path = registry_path(folder)
    if not path.is_file():
        return {}
    try:
        registry = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise PretrainedError(f"{path}: not a readable detector registry ({err})") from None
    if not isinstance(registry, dict) or registry.get("format") != REGISTRY_FORMAT:
        raise PretrainedError(f"{path}: not a {REGISTRY_FORMAT} registry")
    return dict(registry.get("detectors") or {})


def sha256_of(path: str | Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


@cache
def _verified(path: str, expected: str, size: int, mtime_ns: int) -> None:
    """Hash a file once per process (keyed by its size and mtime, so a replaced file is hashed again)."""
    actual = sha256_of(path)
    if actual != expected:
        raise PretrainedError(f"{path}: SHA-256 {actual[:16]}... does not match the registry's {expected[:16]}...; "
                              "the file is incomplete or was changed (reinstall towelgrasp)")


def verified_file(path: Path, expected: str) -> Path:
    if not path.is_file():
        raise PretrainedError(f"{path}: shipped detector file not found (reinstall towelgrasp)")
    stat = path.stat()
    _verified(str(path), expected, stat.st_size, stat.st_mtime_ns)
    return path


def entry(name: str, folder: str | Path | None = None) -> dict[str, Any]:
    """The registry entry of detector ``name``, with a message that lists what is shipped."""
    detectors = read_registry(folder)
    if name not in detectors:
        shipped = ", ".join(sorted(detectors)) or "none"
        raise PretrainedError(f"no pretrained detector {name!r} in {registry_path(folder)} (shipped: {shipped}); "
                              "pass checkpoint=FILE of your own run")
    return detectors[name]


def pretrained_checkpoint(name: str, folder: str | Path | None = None) -> Path:
    """The verified checkpoint file of shipped detector ``name`` ("rgb" or "rgbd")."""
    return _verified_checkpoint(entry(name, folder), folder)


def _verified_checkpoint(record: dict[str, Any], folder: str | Path | None) -> Path:
    return verified_file(Path(folder or assets_dir()) / record["checkpoint"], record["sha256"])


def cache_dir() -> Path:
    """Where derived files go: ``$XDG_CACHE_HOME/towelgrasp`` (default ``~/.cache/towelgrasp``)."""
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "towelgrasp"


def onnx_cache_path(name: str, folder: str | Path | None = None, cache: str | Path | None = None
                    ) -> tuple[Path, Path]:
    """(verified checkpoint, where its ONNX graph is cached) for shipped detector ``name``: the
    graph's name carries the checkpoint's hash, so a new release never reuses an old export.
    training.inference.pretrained_onnx exports it there on first use."""
    record = entry(name, folder)
    checkpoint = _verified_checkpoint(record, folder)
    return checkpoint, Path(cache or cache_dir()) / f"{checkpoint.stem}-{record['sha256'][:16]}.onnx"
