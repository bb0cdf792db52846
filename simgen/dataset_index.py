"""The on-disk bookkeeping of a generated dataset: what is finished, what failed, the index.

A sample is finished when its meta file exists (the writer writes it last). Everything
else is derived from files, never from a process's memory, so a run can be killed at any
moment, resumed by rerunning it, or split into shards that share one folder:

- ``meta/<stem>.json``      a finished sample (the writer's record, with our extra keys)
- ``rejected/<stem>.json``  an index whose every attempt was rejected (not retried: sample
  i is a pure function of (seed, i), so a retry would fail the same way)
- ``summaries/shard-K-of-N.json``  each shard's run summaries (its own file: no races)
- ``annotations.json`` and ``manifest.json``  rebuilt from the above under a file lock,
  written atomically, so concurrent shards never leave them half-written or mixed.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import re
from collections import Counter
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from dataset_contract.io import atomic_write_json
from dataset_contract.reader import ANNOTATIONS_FILE, MANIFEST_FILE, read_json
from dataset_contract.writer import rebuild_index, sample_paths
from simgen.config import ConfigError
from simgen.version import GENERATOR_VERSION

#: Folders a sample's files live in (the writer's layout) and our bookkeeping folders.
SAMPLE_FOLDERS = ("rgb", "depth", "mask", "instance", "meta")
REJECTED_FOLDER = "rejected"
SUMMARY_FOLDER = "summaries"
LOCK_FILE = ".index.lock"

_STEM = re.compile(r"^sample_(\d+)$")
# atomic_write_bytes names its temporaries ".<final name>.<random>.tmp".
_TEMP = re.compile(r"^\.(?P<name>.+)\.[^.]+\.tmp$")


def sample_stem(index: int) -> str:
    """File stem of sample ``index``: ``sample_000042`` (wider past a million)."""
    return f"sample_{index:06d}"


def stem_index(stem: str) -> int | None:
    match = _STEM.match(stem)
    return int(match.group(1)) if match else None


def meta_path(root: Path, index: int) -> Path:
    return sample_paths(root, sample_stem(index))["meta"]


def rejected_path(root: Path, index: int) -> Path:
    return root / REJECTED_FOLDER / f"{sample_stem(index)}.json"


def is_done(root: Path, index: int) -> bool:
    """Finished (meta written) or given up on (rejection record written)."""
    return meta_path(root, index).exists() or rejected_path(root, index).exists()


def write_rejection_record(root: Path, index: int, seed: int, reasons: list[str]) -> None:
    atomic_write_json(rejected_path(root, index), {"index": index, "seed": seed, "attempts": len(reasons),
                                                   "rejections": reasons})


def to_jsonable(value: Any) -> Any:
    """numpy scalars/arrays and tuples to plain JSON types (meta comes from the simulator)."""
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist())
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    return value


def config_fingerprint(sample_config: dict[str, Any]) -> str:
    """Hash of everything that determines a sample's content (seed and sampler config)."""
    return hashlib.sha256(json.dumps(sample_config, sort_keys=True).encode()).hexdigest()[:16]


def _flatten(tree: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(tree, dict):
        out: dict[str, Any] = {}
        for key, value in tree.items():
            out.update(_flatten(value, f"{prefix}.{key}" if prefix else str(key)))
        return out
    return {prefix: tree}


def check_compatible(root: Path, sample_config: dict[str, Any]) -> None:
    """Refuse to mix samples made with different settings, or by another generator version,
    into one dataset folder: resuming it would leave a set that no single config describes.

    Raises ConfigError (a ValueError; the CLI prints it as one line) naming the differing
    keys, e.g. ``seed`` or ``sampler.towel.mass``, or the two versions.
    """
    manifest_file = root / MANIFEST_FILE
    if not manifest_file.is_file():
        return
    manifest = read_json(manifest_file)
    made_by = manifest.get("generator_version")
    if made_by is not None and made_by != GENERATOR_VERSION:
        raise ConfigError(f"{root}: this folder holds samples made by {made_by}, not by this {GENERATOR_VERSION} "
                          "(the same seed and config now give other samples); use another out= or delete the "
                          "folder to generate it again")
    theirs = manifest.get("sample_config")
    if theirs is None or manifest.get("config_fingerprint") == config_fingerprint(sample_config):
        return
    ours_flat, theirs_flat = _flatten(sample_config), _flatten(theirs)
    differing = sorted(k for k in ours_flat.keys() | theirs_flat.keys() if ours_flat.get(k) != theirs_flat.get(k))
    shown = ", ".join(differing[:8]) + (" ..." if len(differing) > 8 else "")
    raise ConfigError(f"{root}: this folder holds samples generated with different settings "
                      f"(differs at: {shown}); use another out= or the same settings")


@contextlib.contextmanager
def index_lock(root: Path) -> Iterator[None]:
    """Exclusive advisory lock, so index rebuilds of concurrent shards serialize: the last
    rebuild always sees every sample finished before it. (On file systems without flock
    the rebuilds may interleave; each is still a consistent snapshot, and
    ``python -m simgen.finalize`` makes the final index.)"""
    root.mkdir(parents=True, exist_ok=True)
    with open(root / LOCK_FILE, "a+") as fh:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh.fileno(), fcntl.LOCK_UN)


def _temp_files(folder: Path) -> Iterable[Path]:
    return (p for p in folder.glob(".*.tmp") if p.is_file()) if folder.is_dir() else ()


def remove_stale_files(root: Path, owns_index: Callable[[int], bool] | None = None) -> int:
    """Delete temporaries and partial samples (files without a meta file) left by a kill.

    ``owns_index(i) -> bool`` limits the clean-up to the calling shard's indices, so a
    shard never touches files another running shard is writing. ``None`` cleans all
    (only when nothing else writes to the folder, e.g. in finalize). Returns the count.
    """
    removed = 0
    for folder in (*SAMPLE_FOLDERS, REJECTED_FOLDER):
        for temp in _temp_files(root / folder):
            index = stem_index(Path(_TEMP.match(temp.name).group("name")).stem) if _TEMP.match(temp.name) else None
            if index is not None and (owns_index is None or owns_index(index)):
                temp.unlink(missing_ok=True)
                removed += 1
    for folder in SAMPLE_FOLDERS[:-1]:
        base = root / folder
        if not base.is_dir():
            continue
        for path in base.iterdir():
            index = stem_index(path.stem)
            if index is None or path.name.startswith("."):
                continue
            if (owns_index is None or owns_index(index)) and not meta_path(root, index).exists():
                path.unlink(missing_ok=True)
                removed += 1
    return removed


def read_rejection_records(root: Path) -> list[dict[str, Any]]:
    folder = root / REJECTED_FOLDER
    return [read_json(p) for p in sorted(folder.glob("*.json"))] if folder.is_dir() else []


def shard_summary_path(root: Path, shard: int, num_shards: int) -> Path:
    return root / SUMMARY_FOLDER / f"shard-{shard:05d}-of-{num_shards:05d}.json"


def append_shard_summary(root: Path, summary: dict[str, Any]) -> None:
    """Append a run summary to this shard's own file (a resumed shard keeps its history)."""
    path = shard_summary_path(root, summary["shard"], summary["num_shards"])
    history = read_json(path)["runs"] if path.is_file() else []
    atomic_write_json(path, {"shard": summary["shard"], "num_shards": summary["num_shards"],
                             "runs": [*history, summary]})


def read_shard_summaries(root: Path) -> list[dict[str, Any]]:
    folder = root / SUMMARY_FOLDER
    return [read_json(p) for p in sorted(folder.glob("shard-*.json"))] if folder.is_dir() else []


def dataset_statistics(metas: list[dict[str, Any]], rejected: list[dict[str, Any]]) -> dict[str, Any]:
    """Dataset-wide counts from disk: accepted, failed, rejections by reason, tag counts."""
    reasons: Counter = Counter()
    for meta in metas:
        reasons.update(meta.get("rejected_attempts", []))
    for record in rejected:
        reasons.update(record.get("rejections", []))
    attempts = len(metas) + sum(reasons.values())
    tag_counts: dict[str, Counter] = {}
    for meta in metas:
        for key, value in (meta.get("tags") or {}).items():
            tag_counts.setdefault(key, Counter())[str(value)] += 1
    versions = sorted({str(m["generator_version"]) for m in metas if "generator_version" in m})
    return {
        "counts": {
            "accepted": len(metas),
            "failed": len(rejected),
            "attempts": attempts,
            "rejected_attempts": sum(reasons.values()),
            "rejection_rate": sum(reasons.values()) / attempts if attempts else 0.0,
            "rejections_by_reason": dict(sorted(reasons.items())),
        },
        "sample_generator_versions": versions,
        "tag_counts": {k: dict(sorted(v.items())) for k, v in sorted(tag_counts.items())},
    }


def _remove_index_temps(root: Path) -> None:
    for temp in _temp_files(root):
        match = _TEMP.match(temp.name)
        if match and match.group("name") in (ANNOTATIONS_FILE, MANIFEST_FILE):
            temp.unlink(missing_ok=True)


def refresh_index(root: Path, manifest_base: dict[str, Any]) -> int:
    """Rebuild annotations.json and manifest.json from the files on disk, atomically and
    under the folder's lock. Returns the number of finished samples indexed."""
    with index_lock(root):
        _remove_index_temps(root)  # left by a kill during an earlier rebuild; we hold the lock
        rejected = read_rejection_records(root)
        shards = read_shard_summaries(root)

        def summarize(metas: list[dict[str, Any]]) -> dict[str, Any]:
            stats = dataset_statistics(metas, rejected)
            texture = manifest_base.get("texture_split", {})
            texture_tags = {k: v for k, v in stats["tag_counts"].items() if "texture" in k}
            return {**stats, "texture_split": {**texture, "tag_counts": texture_tags},
                    "shards": [s["runs"][-1] for s in shards if s.get("runs")]}

        return rebuild_index(root, manifest_base, summarize)
