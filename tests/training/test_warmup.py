"""The learning-rate warm-up (trainer.warmup_steps): the factor, the scheduler left alone,
and an exact resume in the middle of the warm-up."""

from __future__ import annotations

import pytest
import torch
from fixtures.shapes import write_shapes_dataset
from pipeline_helpers import make_trainer, single_thread  # noqa: F401

from training.warmup import scaled_learning_rate, warmup_factor

pytestmark = pytest.mark.usefixtures("single_thread")


def test_factor_ramps_linearly_then_stays_at_one():
    assert [warmup_factor(step, 4) for step in range(6)] == [0.25, 0.5, 0.75, 1.0, 1.0, 1.0]
    assert warmup_factor(0, 0) == 1.0
    with pytest.raises(ValueError, match="trainer.warmup_steps"):
        warmup_factor(0, -1)


def test_the_optimiser_step_sees_the_scaled_rate_and_the_scheduler_keeps_its_own():
    parameter = torch.nn.Parameter(torch.zeros(1))
    optimizer = torch.optim.SGD([parameter], lr=0.5)
    scheduler = torch.optim.lr_scheduler.PolynomialLR(optimizer, total_iters=10, power=0.9)
    parameter.grad = torch.ones(1)
    with scaled_learning_rate(optimizer, 0.2):
        assert optimizer.param_groups[0]["lr"] == pytest.approx(0.1)
        optimizer.step()
    assert float(parameter.detach()) == pytest.approx(-0.1)   # the step used 0.2 x 0.5
    assert optimizer.param_groups[0]["lr"] == 0.5            # and the scheduled rate is back
    scheduler.step()
    assert optimizer.param_groups[0]["lr"] == pytest.approx(0.5 * (1 - 1 / 10) ** 0.9)


@pytest.fixture
def root(tmp_path):
    return write_shapes_dataset(tmp_path / "shapes", count=12, size=40)


def test_warmup_changes_the_first_steps_and_resumes_exactly(tmp_path, root):
    plain = make_trainer(tmp_path / "plain", root, epochs=3, max_steps=4)
    plain.fit()
    straight = make_trainer(tmp_path / "straight", root, epochs=3, max_steps=4, warmup_steps=6)
    straight.fit()
    make_trainer(tmp_path / "resumed", root, epochs=3, max_steps=2, warmup_steps=6).fit()
    make_trainer(tmp_path / "resumed", root, epochs=3, max_steps=4, warmup_steps=6).fit()
    a, b, c = (torch.load(tmp_path / name / "last.pt", weights_only=True) for name in ("straight", "resumed", "plain"))
    for key in a["model"]:
        assert torch.equal(a["model"][key], b["model"][key]), key
    assert a["scheduler"] == b["scheduler"] == c["scheduler"]   # the schedule is not touched by the warm-up
    moved = [key for key in a["model"] if a["model"][key].is_floating_point()
             and not torch.equal(a["model"][key], c["model"][key])]
    assert moved   # smaller first steps: other weights than without the warm-up
