"""The weight average (trainer.ema_decay): its arithmetic, what a checkpoint deploys, and an
exact resume of the average itself."""

from __future__ import annotations

import pytest
import torch
from fixtures.shapes import write_shapes_dataset
from pipeline_helpers import make_trainer, single_thread  # noqa: F401
from torch import nn

from training.weight_average import WeightAverage

pytestmark = pytest.mark.usefixtures("single_thread")


def small_net() -> nn.Module:
    torch.manual_seed(0)
    return nn.Sequential(nn.Conv2d(3, 4, 3), nn.BatchNorm2d(4))


def test_average_follows_the_warmed_up_decay():
    net = small_net()
    start = {k: v.clone() for k, v in net.state_dict().items()}
    average = WeightAverage(net, decay=0.9, warmup=10.0)
    assert average.current_decay() == pytest.approx(0.1)   # (1 + 0) / (10 + 0)
    with torch.no_grad():
        net[0].weight.add_(1.0)
        net[1].num_batches_tracked.fill_(7)
    average.update()
    expected = 0.1 * start["0.weight"] + 0.9 * net[0].weight
    torch.testing.assert_close(average.weights()["0.weight"], expected)
    assert int(average.weights()["1.num_batches_tracked"]) == 7   # integer buffers are copied
    assert average.current_decay() == pytest.approx(2 / 11)
    for _ in range(10_000):
        average.updates += 1
    assert average.current_decay() == 0.9   # capped at the configured decay


def test_bad_decay_names_the_key():
    with pytest.raises(ValueError, match="trainer.ema_decay"):
        WeightAverage(small_net(), decay=1.0)


def test_the_average_is_a_module_apart_that_follows_in_place_loads():
    net = small_net()
    average = WeightAverage(net, decay=0.5)
    trained = {k: v.clone() for k, v in net.state_dict().items()}
    with torch.no_grad():
        average.weights()["0.weight"].zero_()
    assert torch.count_nonzero(average.module[0].weight) == 0
    for key, value in net.state_dict().items():   # the trained weights are not touched
        assert torch.equal(value, trained[key]), key
    net.load_state_dict({k: torch.ones_like(v) if v.is_floating_point() else v for k, v in trained.items()})
    average.update()   # (a resume loads in place: the update still reads the model's weights)
    # the first update's decay is 1/10: 0.1 x 0 + 0.9 x 1
    torch.testing.assert_close(average.module[0].weight, torch.full_like(net[0].weight, 0.9))


@pytest.fixture
def root(tmp_path):
    return write_shapes_dataset(tmp_path / "shapes", count=12, size=40)


def test_checkpoint_deploys_the_average_and_resumes_exactly(tmp_path, root):
    straight = make_trainer(tmp_path / "straight", root, epochs=3, max_steps=4, ema_decay=0.99)
    straight.fit()
    first = make_trainer(tmp_path / "resumed", root, epochs=3, max_steps=2, ema_decay=0.99)
    first.fit()
    second = make_trainer(tmp_path / "resumed", root, epochs=3, max_steps=4, ema_decay=0.99)
    assert second.average is not None and second.average.updates == 2
    second.fit()
    a, b = (torch.load(tmp_path / name / "last.pt", weights_only=True) for name in ("straight", "resumed"))
    assert a["weight_average"]["updates"] == b["weight_average"]["updates"] == 4
    for key in a["model"]:
        assert torch.equal(a["model"][key], b["model"][key]), key
        assert torch.equal(a["trained_model"][key], b["trained_model"][key]), key
    weight = next(k for k, v in a["model"].items() if v.is_floating_point() and v.dim() == 4)
    assert not torch.equal(a["model"][weight], a["trained_model"][weight])   # the average is not the last step
    # The optimiser's weights are what the trainer holds after fit(); the checkpoint deploys the average.
    for key, value in straight.module.model.state_dict().items():
        assert torch.equal(value, a["trained_model"][key]), key


def test_a_run_without_the_average_stores_one_set_of_weights(tmp_path, root):
    make_trainer(tmp_path / "plain", root, max_steps=1).fit()
    state = torch.load(tmp_path / "plain" / "last.pt", weights_only=True)
    assert "trained_model" not in state and "weight_average" not in state
    # Switching the average on when resuming starts it from the weights the run resumes with.
    resumed = make_trainer(tmp_path / "plain", root, max_steps=1, ema_decay=0.99)
    assert resumed.average is not None and resumed.average.updates == 0
    for key, value in resumed.module.model.state_dict().items():
        assert torch.equal(resumed.average.weights()[key], value), key


def test_validation_scores_the_average_and_keeps_training_on_the_trained_weights(tmp_path, root):
    trainer = make_trainer(tmp_path / "run", root, epochs=1, val_root=root, ema_decay=0.99)
    trainer.fit()
    assert "val/f1@20px" in trainer.metrics
    state = torch.load(tmp_path / "run" / "last.pt", weights_only=True)
    for key, value in trainer.module.model.state_dict().items():
        assert torch.equal(value, state["trained_model"][key]), key
    best = torch.load(tmp_path / "run" / "best.pt", weights_only=True)
    for key, value in state["model"].items():   # best.pt deploys the average it scored
        assert torch.equal(value, best["model"][key]), key
