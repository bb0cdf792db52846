"""Releasing a shipped detector's weights again with today's decoding (``redecode=``):
its registry entry's training record carries over, and a file the registry does not know
is refused before anything is generated."""

from __future__ import annotations

import json

import pytest
from hydra import compose, initialize_config_dir
from pipeline_helpers import CONF

from dataset_contract.cli import InputError
from pipeline.release_detector import redecoded_run, trained_block
from training.pretrained import REGISTRY_FORMAT


def release_config(*overrides: str):
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        return compose(config_name="release_detector", overrides=list(overrides))


def test_a_redecoded_entry_keeps_the_build_that_trained_the_weights(tmp_path):
    trained = {"images": 3000, "steps": 7500, "minutes": 25.8, "train_overrides": ["experiment=cpu_demo"]}
    entry = {"checkpoint": "detector_rgb_v3.pt", "trained": trained}
    registry = {"format": REGISTRY_FORMAT, "detectors": {"rgb": entry}}
    (tmp_path / "detectors.json").write_text(json.dumps(registry))
    (tmp_path / "detector_rgb_v3.pt").write_bytes(b"")
    cfg = release_config("channels=rgb", f"redecode={tmp_path / 'detector_rgb_v3.pt'}")
    assert trained_block(cfg, {"step": 1}) == {**trained, "redecoded_from": "detector_rgb_v3.pt"}
    built = trained_block(release_config("channels=rgb"), {"step": 40, "elapsed_seconds": 120.0})
    assert built["steps"] == 40 and built["minutes"] == 2.0 and built["images"] == 3000

    unknown = release_config("channels=rgb", f"redecode={tmp_path / 'other.pt'}")
    with pytest.raises(InputError, match="no entry"):
        trained_block(unknown, {})


def test_redecode_names_a_missing_file(tmp_path):
    cfg = release_config("channels=rgb", f"redecode={tmp_path / 'absent.pt'}", f"out={tmp_path / 'out'}")
    with pytest.raises(InputError, match="redecode=.*is not a file"):
        redecoded_run(cfg)
    assert not (tmp_path / "out").exists()
