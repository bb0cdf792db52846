"""``python -m simgen`` through the real config and the real sampler, at a tiny image size.

One small dataset is generated once per module and checked from every side: it loads
through the contract's reader, passes the validator, its manifest adds up, the card runs
on it, and the same indices made by a 2-worker pool and by 2 shards are identical files.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest
from hydra import compose, initialize_config_dir

from dataset_contract.reader import open_dataset
from dataset_contract.validation import errors, validate_dataset
from simgen import card
from simgen.runner import run

CONF_DIR = Path(__file__).resolve().parents[2] / "conf"
#: Tiny and fast (96x96, the towel dropped flat, clutter on), through the same code paths
#: as the paper-scale config; the close square camera at 96 px (fx scaled with the width keeps its
#: 45 degree field of view), so the towel fills the frame.
TINY = ["camera=close_square", "camera.width=96", "camera.height=96", "camera.fx=115.88", "camera.fy=115.88",
        "textures.resolution=64",
        "render.shadow_size=256", "render.multisamples=0", "crumple=flat", "max_attempts=3", "progress=false"]
N = 4

pytestmark = [pytest.mark.gl, pytest.mark.slow]


def compose_generate(overrides: list[str]):
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        return compose("generate", overrides=[*TINY, *overrides])


def file_digests(root: Path) -> dict[str, str]:
    """sha256 of every sample file (images, depth, masks, meta), keyed by relative path."""
    return {p.relative_to(root).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for folder in ("rgb", "depth", "mask", "instance", "meta", "rejected") if (root / folder).is_dir()
            for p in sorted((root / folder).iterdir())}


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    out = tmp_path_factory.mktemp("single") / "ds"
    summary = run(compose_generate([f"n={N}", f"out={out}", "workers=1"]))
    return out, summary


def test_summary_counts(generated):
    out, summary = generated
    assert summary["status"] == "complete"
    assert summary["planned"] == N and summary["accepted"] + summary["failed"] == N
    assert summary["attempts"] == summary["accepted"] + summary["rejected_attempts"]
    assert sum(summary["rejections_by_reason"].values()) == summary["rejected_attempts"]
    assert summary["cpu_s"] > 0 and summary["wall_s"] > 0
    stored = json.loads(next((out / "summaries").glob("shard-*.json")).read_text())
    assert stored["runs"][-1]["accepted"] == summary["accepted"]


def test_generated_data_loads_and_validates(generated):
    out, summary = generated
    assert errors(validate_dataset(out, decode_images=True)) == []
    dataset = open_dataset(out)
    assert len(dataset) == summary["accepted"] > 0
    manifest = dataset.manifest
    assert manifest["num_samples"] == len(dataset)
    assert manifest["counts"]["accepted"] == summary["accepted"]
    assert manifest["counts"]["rejections_by_reason"] == summary["rejections_by_reason"]
    assert manifest["generator_version"] and manifest["seed"] == 0
    assert manifest["config"]["sampler"]["_target_"] == "simgen.sampler.TowelSampler"
    assert "textures" in manifest["texture_split"]
    for sample in dataset:
        meta = sample.load_meta()
        assert meta["index"] == int(Path(sample.key).stem.split("_")[1])
        np.testing.assert_allclose(sample.points, np.asarray(meta["points"]).reshape(-1, 4))
        assert len(sample.points) == sum(bool(c["visible"]) for c in meta["corners"])
        assert sample.tags == {**sample.tags, **{k: str(v) for k, v in meta["tags"].items()}}
        rgb, depth, mask = sample.load_rgb(), sample.load_depth_mm(), sample.load_mask()
        assert depth.shape == rgb.shape[:2] == mask.shape
        # Depth is stored in millimetres: the towel lies roughly 0.6-1.0 m from the camera.
        assert 400.0 < float(np.median(depth[mask])) < 1200.0


def test_card_on_generated_data(generated, tmp_path):
    out, _ = generated
    result = card.write_card([("synthetic", out)], tmp_path / "card", sheet_count=4, sheet_tile=96)
    stats = result["datasets"][0]
    assert stats["images_with_meta"] == stats["images"]
    assert sum(stats["corner_status_counts"].values()) == 4 * stats["images"]
    assert stats["corner_status_counts"].get("visible", 0) == stats["visible_corners"]
    assert stats["towel_area_px_median"] > 0
    assert any("texture" in tag for tag in stats["tags"])
    assert (tmp_path / "card" / "contact_sheet_synthetic.png").is_file()


def test_same_files_from_worker_pool_and_from_shards(generated, tmp_path):
    single, _ = generated
    pooled = tmp_path / "pooled"
    run(compose_generate([f"n={N}", f"out={pooled}", "workers=2"]))
    sharded = tmp_path / "sharded"
    for shard in (1, 0):
        run(compose_generate([f"n={N}", f"out={sharded}", f"shard={shard}", "num_shards=2"]))
    reference = file_digests(single)
    assert len(reference) >= N
    assert file_digests(pooled) == reference
    assert file_digests(sharded) == reference
    assert json.loads((sharded / "annotations.json").read_text()) == \
        json.loads((single / "annotations.json").read_text())
    assert len(list((sharded / "summaries").glob("shard-*-of-00002.json"))) == 2


def test_rerun_of_a_finished_run_generates_nothing(generated):
    out, summary = generated
    before = file_digests(out)
    again = run(compose_generate([f"n={N}", f"out={out}", "workers=1"]))
    assert again["skipped_existing"] == N and again["accepted"] == again["failed"] == 0
    assert file_digests(out) == before
