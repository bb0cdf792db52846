"""CeDiRNetLoss: hand-computed values, masking rules and learnable uncertainty weights."""

from __future__ import annotations

import math

import pytest
import torch

from training.losses import CeDiRNetLoss
from training.targets import make_batch_targets


def _targets():
    return make_batch_targets([torch.tensor([[10.0, 12.0], [40.0, 30.0]]), torch.zeros((0, 2))],
                              [torch.tensor([0.4, -1.0]), torch.zeros(0)], (64, 48))


def _outputs_from(targets, direction_offset=0.0, orientation_offset=0.0):
    return {"direction": (targets["direction"] + direction_offset).requires_grad_(),
            "orientation": (targets["orientation"] + orientation_offset).requires_grad_()}


def test_perfect_prediction_costs_nothing():
    targets = _targets()
    total, parts = CeDiRNetLoss()(_outputs_from(targets), targets)
    assert float(total.detach()) == pytest.approx(0.0, abs=1e-6)
    assert float(parts["direction"]) == pytest.approx(0.0, abs=1e-7)
    assert float(parts["orientation"]) == pytest.approx(0.0, abs=1e-7)


def test_hand_computed_losses_and_uncertainty_formula():
    targets = _targets()
    outputs = _outputs_from(targets, direction_offset=1.0, orientation_offset=0.5)
    loss = CeDiRNetLoss()
    total, parts = loss(outputs, targets)
    # weights sum to 1 per image, 3 channels off by 1 -> 3 per image; orientation: 2 channels off by
    # 0.5 inside the boxes -> 1.0 for the image with corners, the corner-free image is not counted.
    assert float(parts["direction"]) == pytest.approx(3.0, rel=1e-5)
    assert float(parts["orientation"]) == pytest.approx(1.0, rel=1e-5)
    assert float(total.detach()) == pytest.approx(3.0 / 2 + 1.0 / 2, rel=1e-5)  # s = 1 at start
    with torch.no_grad():
        loss.log_sigma_direction.fill_(math.log(2.0))
        loss.log_sigma_orientation.fill_(math.log(0.5))
    total, parts = loss(outputs, targets)
    expected = 3.0 / (2 * 4.0) + 1.0 / (2 * 0.25) + math.log(2.0 * 0.5)
    assert float(total.detach()) == pytest.approx(expected, rel=1e-5)
    assert float(parts["sigma_direction"]) == pytest.approx(2.0)
    assert float(parts["sigma_orientation"]) == pytest.approx(0.5)


def test_without_uncertainty_the_parts_are_summed():
    targets = _targets()
    loss = CeDiRNetLoss(uncertainty_weighting=False)
    assert list(loss.parameters()) == []
    total, parts = loss(_outputs_from(targets, 1.0, 0.5), targets)
    assert float(total.detach()) == pytest.approx(4.0, rel=1e-5)
    assert float(parts["sigma_direction"]) == 1.0


def test_without_angle_only_direction_counts():
    targets = _targets()
    loss = CeDiRNetLoss(predict_angle=False)
    total, parts = loss({"direction": targets["direction"] + 1.0}, targets)
    assert float(total.detach()) == pytest.approx(3.0, rel=1e-5)
    assert float(parts["orientation"]) == 0.0


def test_hole_pixels_are_ignored():
    targets = _targets()
    outputs = _outputs_from(targets)
    with torch.no_grad():
        outputs["direction"][0, :, 12, 10] += 100.0  # the corner pixel itself: in the 5x5 hole
    _, parts = CeDiRNetLoss()(outputs, targets)
    assert float(parts["direction"]) == pytest.approx(0.0, abs=1e-7)


def test_uncertainty_weights_change_after_one_optimizer_step():
    torch.manual_seed(0)
    targets = _targets()
    loss = CeDiRNetLoss()
    head = torch.nn.Conv2d(1, 5, 3, padding=1)
    optimizer = torch.optim.Adam(list(head.parameters()) + list(loss.parameters()), lr=1e-2)
    before = [p.detach().clone() for p in loss.parameters()]
    assert len(before) == 2
    out = head(torch.rand(2, 1, 48, 64))
    total, _ = loss({"direction": out[:, :3], "orientation": out[:, 3:]}, targets)
    optimizer.zero_grad()
    total.backward()
    optimizer.step()
    after = list(loss.parameters())
    assert all(not torch.equal(a, b) for a, b in zip(before, after))


def test_missing_orientation_output_is_a_clear_error():
    targets = _targets()
    with pytest.raises(KeyError, match="predict_angle"):
        CeDiRNetLoss()({"direction": targets["direction"]}, targets)
    with pytest.raises(KeyError, match="direction_weight"):
        CeDiRNetLoss()({"direction": targets["direction"]}, {"direction": targets["direction"]})


def test_hard_background_moves_the_background_share_onto_wrong_pixels():
    targets = _targets()
    outputs = _outputs_from(targets, direction_offset=0.01)
    with torch.no_grad():
        outputs["direction"][0, :, 40:46, 50:60] += 1.0  # a false sink far from both corners
    even = CeDiRNetLoss(uncertainty_weighting=False)
    focused = CeDiRNetLoss(uncertainty_weighting=False, hard_background_gamma=1.0)
    _, even_parts = even(outputs, targets)
    _, focused_parts = focused(outputs, targets)
    # evenly spread, the 60-pixel sink is ~2 % of the background; focused, it carries most of it
    assert float(focused_parts["direction"]) > 5 * float(even_parts["direction"])
    error = (outputs["direction"] - targets["direction"]).abs().detach().mean(dim=1, keepdim=True)
    weight = focused._focus_background(targets["direction_weight"], error, targets["orientation_mask"])
    background = (targets["orientation_mask"] == 0) & (targets["direction_weight"] > 0)
    for image in range(2):  # each image's background keeps its share; the boxes keep theirs
        share = (targets["direction_weight"][image] * background[image]).sum()
        assert float((weight[image] * background[image]).sum()) == pytest.approx(float(share), rel=1e-5)
        inside = ~background[image]
        assert torch.equal(weight[image][inside], targets["direction_weight"][image][inside])
    sink = weight[0, 0, 40:46, 50:60].sum() / (weight[0] * background[0]).sum()
    assert float(sink) > 0.5


def test_hard_background_gamma_zero_is_the_paper_loss():
    targets = _targets()
    outputs = _outputs_from(targets, direction_offset=0.3, orientation_offset=0.1)
    total_paper, _ = CeDiRNetLoss()(outputs, targets)
    total_zero, _ = CeDiRNetLoss(hard_background_gamma=0.0)(outputs, targets)
    assert float(total_zero.detach()) == float(total_paper.detach())
    with pytest.raises(ValueError, match="hard_background_gamma"):
        CeDiRNetLoss(hard_background_gamma=-1.0)
