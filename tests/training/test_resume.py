"""Exact resume: 2 steps, a restart from last.pt, 2 more steps == 4 straight steps
(bitwise on CPU), with augmentation and dropout on, across an epoch boundary."""

from __future__ import annotations

import shutil

import pytest
import torch
from fixtures.shapes import write_shapes_dataset
from pipeline_helpers import make_trainer, single_thread, tiny_model_config  # noqa: F401

from training.checkpoint import CheckpointError

pytestmark = pytest.mark.usefixtures("single_thread")


@pytest.fixture
def root(tmp_path):
    return write_shapes_dataset(tmp_path / "shapes", count=12, size=40)  # 3 steps per epoch at batch 4


def final_state(run_dir):
    return torch.load(run_dir / "last.pt", weights_only=True)


def test_two_plus_two_steps_equal_four(tmp_path, root):
    config = tiny_model_config(dropout=0.3)  # dropout draws from the global RNG: resume must restore it
    straight = make_trainer(tmp_path / "straight", root, epochs=3, max_steps=4, model_config=config)
    straight.fit()
    first = make_trainer(tmp_path / "resumed", root, epochs=3, max_steps=2, model_config=config)
    first.fit()
    assert first.step == 2 and first.step_in_epoch == 2
    second = make_trainer(tmp_path / "resumed", root, epochs=3, max_steps=4, model_config=config)
    assert second.step == 2
    second.fit()
    a, b = final_state(tmp_path / "straight"), final_state(tmp_path / "resumed")
    assert a["step"] == b["step"] == 4 and a["epoch"] == b["epoch"] == 1
    for key in a["model"]:
        assert torch.equal(a["model"][key], b["model"][key]), key
    for key in a["loss"]:
        assert torch.equal(a["loss"][key], b["loss"][key]), key
    for key, sa in a["optimizer"]["state"].items():
        assert torch.equal(sa["exp_avg"], b["optimizer"]["state"][key]["exp_avg"])
    assert a["scheduler"] == b["scheduler"]
    assert torch.equal(a["rng"]["torch"], b["rng"]["torch"])


def test_resume_refuses_a_different_model(tmp_path, root):
    make_trainer(tmp_path / "run", root, max_steps=1).fit()
    with pytest.raises(CheckpointError, match="separate_heads"):
        make_trainer(tmp_path / "run", root, model_config=tiny_model_config(separate_heads=False))
    with pytest.raises(CheckpointError, match="planned"):
        make_trainer(tmp_path / "run", root, epochs=7)


def test_resume_refuses_regenerated_data(tmp_path, root):
    """Same keys, same count, other content (a dataset made again in place): the finished
    or half-finished run must not be continued, nor reported as trained on it."""
    make_trainer(tmp_path / "run", root, max_steps=1).fit()
    make_trainer(tmp_path / "run", root)  # unchanged data: resumes
    regenerated = write_shapes_dataset(tmp_path / "regenerated", count=12, size=40, seed=99)
    shutil.rmtree(root)
    shutil.copytree(regenerated, root)
    with pytest.raises(CheckpointError, match="other data"):
        make_trainer(tmp_path / "run", root)
    assert make_trainer(tmp_path / "run", root, resume=False).step == 0


def test_resume_errors_name_the_file(tmp_path, root):
    with pytest.raises(CheckpointError, match="resume=true"):
        make_trainer(tmp_path / "empty", root, resume=True)
    make_trainer(tmp_path / "run", root, max_steps=1).fit()
    (tmp_path / "run" / "last.pt").write_bytes(b"garbage")
    with pytest.raises(CheckpointError, match="last.pt: not a readable checkpoint"):
        make_trainer(tmp_path / "run", root)
    fresh = make_trainer(tmp_path / "run", root, resume=False)
    assert fresh.step == 0


def test_fine_tuning_starts_from_the_pretrained_weights(tmp_path, root):
    pre = make_trainer(tmp_path / "pre", root, max_steps=2)
    pre.fit()
    fine = make_trainer(tmp_path / "fine", root, init_from=str(tmp_path / "pre" / "last.pt"))
    assert fine.step == 0
    for key, value in pre.module.model.state_dict().items():
        assert torch.equal(value, fine.module.model.state_dict()[key])
    with pytest.raises(CheckpointError, match="predict_angle"):
        make_trainer(tmp_path / "fine2", root, init_from=str(tmp_path / "pre" / "last.pt"),
                     model_config=tiny_model_config(predict_angle=False))
