"""The command lines: config typos name the key; the entry points run end to end; the
submitit local launcher runs a sharded multirun into one folder."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from hydra.errors import ConfigCompositionException

from dataset_contract.reader import open_dataset
from dataset_contract.validation import errors, validate_dataset
from simgen.runner import run

REPO = Path(__file__).resolve().parents[2]
CONF_DIR = REPO / "conf"
#: Tiny and fast (96x96, the towel dropped flat, clutter on), through the same code paths
#: as the paper-scale config; fx scaled with the width keeps the 45 degree field of view.
TINY = ["camera=close_square", "camera.width=96", "camera.height=96", "camera.fx=115.88", "camera.fy=115.88",
        "textures.resolution=64",
        "render.shadow_size=256", "render.multisamples=0", "crumple=flat", "max_attempts=3", "progress=false"]


def _env() -> dict[str, str]:
    return {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), "HF_HUB_OFFLINE": "1"}


@pytest.mark.parametrize("override", ["nn=3", "towel.sizee=3", "camera.widht=96"])
def test_typo_in_an_override_names_the_key(override):
    key = override.split("=")[0]
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"), \
            pytest.raises(ConfigCompositionException) as info:
        compose("generate", overrides=[override])
    assert key in str(info.value) + str(info.value.__cause__)


def test_typo_at_the_command_line_is_a_clear_error(tmp_path):
    result = subprocess.run([sys.executable, "-m", "simgen", "towel.sizee=3", f"out={tmp_path / 'ds'}",
                             f"hydra.run.dir={tmp_path / 'h'}"], cwd=REPO, env=_env(), capture_output=True,
                            text=True, timeout=60)
    assert result.returncode != 0
    assert "towel.sizee" in result.stderr
    assert not (tmp_path / "ds").exists()  # nothing written


@pytest.mark.gl
def test_typo_added_to_a_group_is_named_when_the_sampler_is_built(tmp_path):
    # '+' gets past Hydra's struct check, as a typo inside a group's YAML file would.
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        cfg = compose("generate", overrides=[*TINY, "n=1", f"out={tmp_path / 'ds'}",
                                             "+towel.sizee=3"])
    with pytest.raises(Exception, match=r"towel\.sizee"):
        run(cfg)
    assert not (tmp_path / "ds").exists()  # failed before writing anything


@pytest.mark.slow
@pytest.mark.gl
def test_submitit_local_multirun_then_finalize_and_card(tmp_path):
    out = tmp_path / "ds"
    sweep = subprocess.run(
        [sys.executable, "-m", "simgen", "-m", "hydra/launcher=submitit_local", "shard=range(0,2)", "num_shards=2",
         "n=4", "views_per_configuration=2", *TINY, f"out={out}", f"hydra.sweep.dir={tmp_path / 'sweep'}",
         "hydra.launcher.timeout_min=5"],
        cwd=REPO, env=_env(), capture_output=True, text=True, timeout=240)
    assert sweep.returncode == 0, sweep.stdout[-2000:] + sweep.stderr[-3000:]
    summaries = sorted((out / "summaries").glob("shard-*-of-00002.json"))
    assert len(summaries) == 2
    runs = [json.loads(p.read_text())["runs"][-1] for p in summaries]
    # each shard owns one configuration and both of its views
    assert all(r["status"] == "complete" and r["planned"] == 2 for r in runs)

    final = subprocess.run([sys.executable, "-m", "simgen.finalize", str(out)], cwd=REPO, env=_env(),
                           capture_output=True, text=True, timeout=60)
    assert final.returncode == 0, final.stderr[-2000:]
    accepted = sum(r["accepted"] for r in runs)
    assert len(open_dataset(out)) == accepted
    assert errors(validate_dataset(out)) == []
    card = subprocess.run([sys.executable, "-m", "simgen.card", str(out), f"out={tmp_path / 'card'}",
                           "contact_sheet.tile=96"], cwd=REPO, env=_env(), capture_output=True, text=True,
                          timeout=120)
    assert card.returncode == 0, card.stderr[-2000:]
    assert f"| images | {accepted} |" in (tmp_path / "card" / "card.md").read_text()


@pytest.mark.parametrize("override, key", [("n=0", "'n'"), ("n=-3", "'n'"), ("n=abc", "'n'"), ("seed=-3", "'seed'"),
                                           ("camera.width=7", "'camera.width'"), ("workers=0", "'workers'"),
                                           ("shard=4", "'shard'")])
def test_bad_run_settings_are_refused_before_anything_is_written(tmp_path, override, key):
    from simgen.config import ConfigError
    from simgen.runner import check_run_config

    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        cfg = compose("generate", overrides=[override])
    with pytest.raises(ConfigError, match=key):
        check_run_config(cfg, tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_cli_error_is_one_line_with_status_2_and_leaves_no_files(tmp_path):
    a_file = tmp_path / "taken"
    a_file.write_text("x")
    for override, named in ((f"out={tmp_path / 'new'}", None), (f"out={a_file}", str(a_file))):
        args = ["n=0", override] if named is None else [override]
        done = subprocess.run([sys.executable, "-m", "simgen", *args], cwd=tmp_path, env=_env(),
                              capture_output=True, text=True, timeout=120)
        assert done.returncode == 2, done.stderr
        lines = [line for line in done.stderr.splitlines() if line.strip()]
        assert len(lines) == 1 and lines[0].startswith("simgen: error:"), done.stderr
        assert ("'n'" if named is None else named) in lines[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["taken"]   # no dataset, no outputs/ folder
