"""Kill ``python -m simgen`` with SIGKILL mid-run, rerun it: the dataset is complete and consistent."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from dataset_contract.reader import open_dataset
from dataset_contract.validation import errors, validate_dataset

REPO = Path(__file__).resolve().parents[2]
N = 6
#: Tiny and fast (96x96, the towel dropped flat, clutter on), through the same code paths
#: as the paper-scale config; fx scaled with the width keeps the 45 degree field of view.
TINY = ["camera=close_square", "camera.width=96", "camera.height=96", "camera.fx=115.88", "camera.fy=115.88",
        "textures.resolution=64",
        "render.shadow_size=256", "render.multisamples=0", "crumple=flat", "max_attempts=3", "progress=false",
        "index_every_s=0"]

pytestmark = [pytest.mark.gl, pytest.mark.slow]


def simgen_command(out: Path, hydra_dir: Path) -> list[str]:
    return [sys.executable, "-m", "simgen", *TINY, f"n={N}", f"out={out}", "workers=2", f"hydra.run.dir={hydra_dir}"]


def test_sigkill_then_rerun_gives_a_complete_consistent_dataset(tmp_path):
    out = tmp_path / "ds"
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    # Own session, so the kill takes the worker processes down with the parent.
    proc = subprocess.Popen(simgen_command(out, tmp_path / "h1"), cwd=REPO, env=env, start_new_session=True,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline and proc.poll() is None:
        if len(list((out / "meta").glob("*.json"))) >= 2:
            break
        time.sleep(0.05)
    assert proc.poll() is None, "run ended before it could be killed: " + proc.stdout.read().decode()[-2000:]
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    proc.stdout.close()
    finished_before = {p.stem for p in (out / "meta").glob("*.json")}
    assert 2 <= len(finished_before) < N

    # The index written before the kill lists only complete samples.
    if (out / "annotations.json").exists():
        listed = json.loads((out / "annotations.json").read_text())
        assert all(Path(key).stem in finished_before for key in listed)

    rerun = subprocess.run(simgen_command(out, tmp_path / "h2"), cwd=REPO, env=env, capture_output=True,
                           text=True, timeout=180)
    assert rerun.returncode == 0, rerun.stderr[-3000:]

    meta_files = {p.stem: json.loads(p.read_text()) for p in (out / "meta").glob("*.json")}
    rejected = {p.stem for p in (out / "rejected").glob("*.json")} if (out / "rejected").is_dir() else set()
    assert len(meta_files) + len(rejected) == N  # every index finished or recorded as failed
    assert finished_before <= set(meta_files)
    annotations = json.loads((out / "annotations.json").read_text())
    assert {Path(k).stem for k in annotations} == set(meta_files)
    for key, entry in annotations.items():
        assert entry["points"] == meta_files[Path(key).stem]["points"]
    assert not list(out.rglob("*.tmp"))
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["num_samples"] == len(meta_files)
    assert manifest["counts"]["accepted"] == len(meta_files)
    assert manifest["counts"]["failed"] == len(rejected)
    runs = json.loads((out / "summaries" / "shard-00000-of-00001.json").read_text())["runs"]
    assert runs[-1]["status"] == "complete"
    assert runs[-1]["skipped_existing"] >= len(finished_before)
    assert runs[-1]["accepted"] + runs[-1]["failed"] + runs[-1]["skipped_existing"] == N
    assert len(open_dataset(out)) == len(meta_files)
    assert errors(validate_dataset(out)) == []
