"""``python -m training``, ``training.export_onnx`` and ``training.web`` refuse bad input in one line
naming the key or path, with exit status 2, before anything is built or written: no run
folder, no dataset cache, no ./outputs folder (the subprocess runs in an empty folder)."""

from __future__ import annotations

import pickle

import pytest
import torch
from cli_helpers import assert_refused, files_under, run_cli
from fixtures.shapes import write_shapes_dataset


class NotATensor:
    """A pickled object a safe (weights_only) load refuses."""


@pytest.fixture
def workdir(tmp_path):
    """An empty working folder, plus a shapes dataset and bad checkpoint files beside it."""
    (tmp_path / "cwd").mkdir()
    write_shapes_dataset(tmp_path / "shapes", count=4, size=32)
    (tmp_path / "garbage.pt").write_bytes(b"\x00not a checkpoint" * 64)
    torch.save({"model": NotATensor()}, tmp_path / "object.pt")
    (tmp_path / "plain_pickle.pt").write_bytes(pickle.dumps({"model": 1}))
    torch.save({"weights": torch.zeros(2)}, tmp_path / "foreign.pt")
    return tmp_path


def _refused(workdir, args, named):
    before = files_under(workdir)
    done = run_cli("training", *args, cwd=workdir / "cwd")
    line = assert_refused(done, "training", *named)
    assert files_under(workdir) == before, "a refused run wrote files"
    return line


@pytest.mark.parametrize("args, named", [
    (["trainer.batch_size=0"], ["trainer.batch_size", "0"]),
    (["trainer.batch_size=-4"], ["trainer.batch_size", "-4"]),
    (["trainer.batch_size=2.5"], ["trainer.batch_size", "2.5"]),
    (["trainer.epochs=0"], ["trainer.epochs"]),
    (["trainer.epochs=-1"], ["trainer.epochs"]),
    (["trainer.resume=maybe"], ["trainer.resume"]),
    (["trainer.epochss=3"], ["trainer.epochss"]),                   # a typo'd key: Hydra's error, on one line
    (["experiment=pretrain_synthetik"], ["pretrain_synthetik"]),     # a typo'd group option
    (["trainer.epochs=[1"], ["trainer.epochs=[1"]),                  # an override Hydra cannot parse
    (["data.channels=rgb"], ["data.channels=rgb", "model.in_channels=4"]),   # an RGB set for an RGB-D model
    (["data.channels=rgbdx"], ["data.channels", "rgbdx"]),
    (["method=heatmap", "loss.heatmap_loss=focal"], ["loss.heatmap_loss=focal", "method.centre_on_pixel=true"]),
    (["method=heatmap", "loss.heatmap_loss=dice"], ["loss.heatmap_loss", "dice"]),
])
def test_bad_settings(workdir, args, named):
    _refused(workdir, [*args, f"synthetic_root={workdir / 'shapes'}"], named)


def test_missing_dataset_folders_name_the_key_the_user_sets(workdir):
    _refused(workdir, [f"synthetic_root={workdir / 'nowhere'}"], ["synthetic_root=", "nowhere", "not found"])
    _refused(workdir, ["experiment=finetune_vicos", f"dataset_root={workdir / 'no_vicos'}"],
             ["dataset_root=", "no_vicos", "not found"])
    _refused(workdir, [f"synthetic_root={workdir / 'garbage.pt'}"], ["synthetic_root=", "is a file"])


@pytest.mark.parametrize("name, problem", [
    ("nowhere.pt", "checkpoint file not found"), ("garbage.pt", "not a readable checkpoint"),
    ("object.pt", "not a readable checkpoint"), ("plain_pickle.pt", "not a readable checkpoint"),
    ("foreign.pt", "missing key"),
])
def test_init_from_that_is_missing_or_does_not_read(workdir, name, problem):
    line = _refused(workdir, [f"synthetic_root={workdir / 'shapes'}", f"trainer.init_from={workdir / name}"],
                    ["trainer.init_from=", name, problem])
    assert "weights_only" not in line  # never torch's advice to retry the load unsafely


def test_resume_without_or_with_a_corrupt_checkpoint(workdir):
    run_dir = workdir / "run"
    _refused(workdir, [f"synthetic_root={workdir / 'shapes'}", f"run_dir={run_dir}", "trainer.resume=true"],
             ["trainer.resume=true", "last.pt"])
    run_dir.mkdir()
    (run_dir / "last.pt").write_bytes(b"truncated")
    _refused(workdir, [f"synthetic_root={workdir / 'shapes'}", f"run_dir={run_dir}"],
             ["cannot resume", "last.pt", "trainer.resume=false"])


def test_export_onnx_refuses_missing_and_corrupt_checkpoints(workdir):
    for args, named in (([], ["'checkpoint'", "usage"]),
                        ([f"checkpoint={workdir / 'nowhere.pt'}"], ["checkpoint=", "nowhere.pt", "not found"]),
                        ([f"checkpoint={workdir / 'object.pt'}"], ["object.pt", "not a readable checkpoint"]),
                        ([f"checkpoint={workdir / 'garbage.pt'}"], ["garbage.pt", "not a readable checkpoint"])):
        before = files_under(workdir)
        assert_refused(run_cli("training.export_onnx", *args, cwd=workdir / "cwd"), "export_onnx", *named)
        assert files_under(workdir) == before


def test_start_removes_stale_temporary_checkpoints_only(workdir):
    """A kill between fsync and rename leaves a complete .last.pt.<random>.tmp: the next
    start deletes it (and best.pt's), never other files."""
    run_dir = workdir / "run"
    run_dir.mkdir()
    stale = [run_dir / ".last.pt.k3j_x9q2.tmp", run_dir / ".best.pt.abcd1234.tmp"]
    kept = [run_dir / ".last.pt.tmp", run_dir / "notes.tmp", run_dir / ".other.pt.abcd1234.tmp",
            run_dir / ".last.pt.abcd1234.tmp.bak"]
    for path in stale + kept:
        path.write_bytes(b"complete but never renamed")
    done = run_cli("training", "model=tiny", "localizer=voting", f"synthetic_root={workdir / 'shapes'}",
                   f"run_dir={run_dir}", "data.size=32", "trainer.max_steps=1", "trainer.epochs=1",
                   "trainer.num_workers=0", "trainer.progress=false", "trainer.tensorboard=false",
                   "trainer.device=cpu", cwd=workdir / "cwd")
    assert done.returncode == 0, done.stderr[-3000:]
    assert not any(p.exists() for p in stale) and all(p.exists() for p in kept)
    assert (run_dir / "last.pt").is_file() and "removed 2 stale temporary checkpoint" in done.stdout + done.stderr
    assert files_under(workdir / "cwd") == []  # no ./outputs, no Hydra run folder, no log file


@pytest.mark.parametrize("args, named", [
    (["checkpoint=pretrained:rgbx"], ["checkpoint=pretrained:rgbx", "no pretrained detector 'rgbx'"]),
    (["checkpoint={w}/nowhere.pt"], ["checkpoint=", "nowhere.pt", "not found"]),
    (["checkpoint={w}/garbage.pt"], ["garbage.pt", "not a readable checkpoint"]),
    (["checkpoint={w}/object.pt"], ["object.pt", "not a readable checkpoint"]),
    (["checkpoint={w}/garbage.pt", "port=0"], ["port", "1-65535", "0"]),
    (["checkpoint={w}/garbage.pt", "port=70000"], ["port", "70000"]),
    (["checkpoint={w}/garbage.pt", "port=http"], ["port", "http"]),
    (["checkpoint={w}/garbage.pt", "max_upload_mb=0"], ["max_upload_mb", "0"]),
    (["checkpoint={w}/garbage.pt", "intrinsics=realsens"], ["intrinsics=realsens", "unknown camera preset"]),
    (["checkpoint={w}/garbage.pt", "intrinsics=default"], ["intrinsics=default", "per sample"]),
    (["checkpoint={w}/garbage.pt", "portt=80"], ["portt"]),     # a typo'd key: Hydra's error, on one line
])
def test_web_refuses_bad_input_before_serving(workdir, args, named):
    pytest.importorskip("nicegui", reason="the web extra is not installed (pip install -e '.[web]')")
    before = files_under(workdir)
    done = run_cli("training.web", *(a.format(w=workdir) for a in args), cwd=workdir / "cwd", timeout=120)
    line = assert_refused(done, "web", *named)
    assert "weights_only" not in line
    assert files_under(workdir) == before
