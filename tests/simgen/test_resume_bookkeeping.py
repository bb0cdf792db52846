"""The on-disk bookkeeping that makes runs resumable and shards safe (no simulator needed).

Samples are written with the dataset contract's writer, as the runner does; what a
SIGKILL leaves behind (temporaries, files without a meta file) is created by hand.
"""

from __future__ import annotations

import json
import multiprocessing

import numpy as np
import pytest

from dataset_contract.reader import open_dataset
from dataset_contract.validation import errors, validate_dataset
from dataset_contract.writer import write_sample
from simgen.dataset_index import (
    check_compatible,
    config_fingerprint,
    is_done,
    refresh_index,
    remove_stale_files,
    sample_stem,
    write_rejection_record,
)
from simgen.finalize import finalize_dataset
from simgen.runner import shard_indices
from simgen.version import GENERATOR_VERSION

SAMPLE_CONFIG = {"seed": 0, "sampler": {"_target_": "x.Y", "towel": {"mass": 0.1}}}


def _write(root, index, tags=None):
    rgb = np.full((16, 16, 3), index, np.uint8)
    meta = {"index": index, "tags": tags or {"towel_texture": "plain_white"}, "rejected_attempts": ["not_settled"]}
    write_sample(root, sample_stem(index), rgb, np.array([[3.0, 4.0, 1.0, 2.0]]), depth_mm=np.ones((16, 16)),
                 mask=np.ones((16, 16), bool), instance=np.ones((16, 16), np.uint8), meta=meta)


def _base():
    return {"seed": 0, "sample_config": SAMPLE_CONFIG, "config_fingerprint": config_fingerprint(SAMPLE_CONFIG)}


@pytest.mark.parametrize(("start", "n", "num_shards"), [(0, 10, 1), (0, 10, 3), (7, 20, 4), (5, 2, 8)])
def test_shards_partition_the_index_range(start, n, num_shards):
    parts = [shard_indices(start, n, k, num_shards) for k in range(num_shards)]
    flat = sorted(i for part in parts for i in part)
    assert flat == list(range(start, start + n))
    for k, part in enumerate(parts):
        assert all(i % num_shards == k for i in part)


def test_bad_shard_is_a_clear_error():
    with pytest.raises(ValueError, match="shard=4"):
        shard_indices(0, 10, 4, 4)


def test_kill_leftovers_are_removed_only_for_own_shard(tmp_path):
    _write(tmp_path, 0)
    _write(tmp_path, 1)
    # Sample 2 (shard 0 of 2) and 3 (shard 1) were killed mid-write: images without meta.
    for index in (2, 3):
        (tmp_path / "rgb" / f"{sample_stem(index)}.jpg").write_bytes(b"partial")
        (tmp_path / "depth" / f".{sample_stem(index)}.npy.abc123xy.tmp").write_bytes(b"half")
    removed = remove_stale_files(tmp_path, owns_index=lambda i: i % 2 == 0)
    assert removed == 2
    assert not (tmp_path / "rgb" / "sample_000002.jpg").exists()
    assert (tmp_path / "rgb" / "sample_000003.jpg").exists()  # another shard's: untouched
    assert (tmp_path / "rgb" / "sample_000000.jpg").exists() and (tmp_path / "meta" / "sample_000000.json").exists()
    assert remove_stale_files(tmp_path) == 2  # finalize's mode: everything
    assert not list(tmp_path.rglob("*.tmp"))


def test_index_and_manifest_are_rebuilt_from_disk(tmp_path):
    for index in (0, 1, 4):
        _write(tmp_path, index, tags={"towel_texture": "checkered" if index else "plain_white"})
    write_rejection_record(tmp_path, 2, seed=0, reasons=["nan", "nan", "off_table"])
    (tmp_path / ".annotations.json.zz99zz99.tmp").write_text("{")  # left by a kill during a rebuild
    assert refresh_index(tmp_path, _base()) == 3
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    assert manifest["counts"] == {"accepted": 3, "failed": 1, "attempts": 9, "rejected_attempts": 6,
                                  "rejection_rate": 6 / 9,
                                  "rejections_by_reason": {"nan": 2, "not_settled": 3, "off_table": 1}}
    assert manifest["texture_split"]["tag_counts"] == {"towel_texture": {"checkered": 2, "plain_white": 1}}
    assert manifest["sample_tags"]["rgb/sample_000004.jpg"] == {"towel_texture": "checkered"}
    assert is_done(tmp_path, 2) and is_done(tmp_path, 4) and not is_done(tmp_path, 3)
    assert not list(tmp_path.glob(".*.tmp"))
    dataset = open_dataset(tmp_path)
    assert [s.key for s in dataset] == ["rgb/sample_000000.jpg", "rgb/sample_000001.jpg", "rgb/sample_000004.jpg"]
    assert errors(validate_dataset(tmp_path)) == []


def test_finalize_cleans_and_indexes(tmp_path):
    _write(tmp_path, 0)
    refresh_index(tmp_path, _base())
    _write(tmp_path, 1)  # finished after the last index refresh (e.g. a shard was killed)
    (tmp_path / "rgb" / "sample_000002.jpg").write_bytes(b"partial")
    assert any("no annotation entry" in p.message for p in validate_dataset(tmp_path))
    manifest = finalize_dataset(tmp_path)
    assert manifest["num_samples"] == 2 and manifest["config_fingerprint"] == config_fingerprint(SAMPLE_CONFIG)
    assert errors(validate_dataset(tmp_path)) == []


def test_finalize_names_a_folder_without_manifest(tmp_path):
    with pytest.raises(ValueError, match="manifest.json"):
        finalize_dataset(tmp_path)


def test_mixing_settings_in_one_folder_is_refused_naming_the_key(tmp_path):
    _write(tmp_path, 0)
    refresh_index(tmp_path, _base())
    check_compatible(tmp_path, SAMPLE_CONFIG)  # same settings: fine
    changed = {"seed": 0, "sampler": {"_target_": "x.Y", "towel": {"mass": 0.2}}}
    with pytest.raises(ValueError, match=r"sampler\.towel\.mass"):
        check_compatible(tmp_path, changed)


def test_a_folder_made_by_another_generator_version_is_refused(tmp_path):
    """Same seed and config, other code: resuming would mix samples of two generators."""
    _write(tmp_path, 0)
    refresh_index(tmp_path, {**_base(), "generator_version": GENERATOR_VERSION})
    check_compatible(tmp_path, SAMPLE_CONFIG)  # this version: fine
    refresh_index(tmp_path, {**_base(), "generator_version": "simgen-0.9.0"})
    with pytest.raises(ValueError, match=r"made by simgen-0\.9\.0"):
        check_compatible(tmp_path, SAMPLE_CONFIG)


def _rebuild_many(root, rounds):
    for _ in range(rounds):
        refresh_index(root, _base())


def test_concurrent_rebuilds_never_corrupt_the_index(tmp_path):
    for index in range(6):
        _write(tmp_path, index)
    ctx = multiprocessing.get_context("spawn")
    procs = [ctx.Process(target=_rebuild_many, args=(tmp_path, 15)) for _ in range(3)]
    for p in procs:
        p.start()
    for _ in range(30):  # read while the others write: always a complete, parseable index
        annotations = json.loads((tmp_path / "annotations.json").read_text()) \
            if (tmp_path / "annotations.json").exists() else {}
        assert len(annotations) in (0, 6)
    for p in procs:
        p.join(timeout=60)
        assert p.exitcode == 0
    assert len(json.loads((tmp_path / "annotations.json").read_text())) == 6
    assert not list(tmp_path.glob(".*.tmp"))
