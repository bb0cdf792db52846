"""BatchNorm folding of DenseRegNet's timm encoder: same outputs, fewer layers, a safe fallback."""

from __future__ import annotations

import warnings

import pytest
import torch
from torch import nn

from training.inference import GraspPointDetector, run_network
from training.localization import build_localizer
from training.models import build_dense_regnet
from training.models.batchnorm_folding import fold_batch_norms


def _trained_looking(module: nn.Module) -> nn.Module:
    """Running statistics and affine parameters far from the identity, as after training."""
    torch.manual_seed(0)
    for norm in module.modules():
        if isinstance(norm, nn.BatchNorm2d):
            norm.running_mean.uniform_(-0.5, 0.5)
            norm.running_var.uniform_(0.5, 2.0)
            norm.weight.data.uniform_(0.5, 1.5)
            norm.bias.data.uniform_(-0.2, 0.2)
    return module.eval()


@pytest.fixture(scope="module")
def mobilenet_regnet() -> nn.Module:
    model = build_dense_regnet("mobilenetv2_100", in_channels=4, pretrained=False, pyramid_channels=32,
                               segmentation_channels=32)
    return _trained_looking(model)


def test_mobilenet_blocks_fold_and_keep_their_activations(mobilenet_regnet):
    norms = sum(isinstance(m, nn.BatchNorm2d) for m in mobilenet_regnet.modules())
    activations = sum(isinstance(m, nn.ReLU6) for m in mobilenet_regnet.modules())
    assert norms == 51
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        folded = fold_batch_norms(mobilenet_regnet, example_input=torch.rand(1, 4, 64, 64))
    assert not any(isinstance(m, nn.BatchNorm2d) for m in folded.modules())
    assert sum(isinstance(m, nn.ReLU6) for m in folded.modules()) == activations
    assert sum(isinstance(m, nn.BatchNorm2d) for m in mobilenet_regnet.modules()) == norms   # the original stays
    image = torch.rand(2, 4, 96, 128)
    with torch.no_grad():
        expected, result = mobilenet_regnet(image), folded(image)
    for key in expected:
        torch.testing.assert_close(result[key], expected[key], atol=1e-4, rtol=1e-4)


class ConvBnAct(nn.Module):
    """A block with one of TIMM_PAIRS' names whose forward also reads the raw convolution."""

    def __init__(self) -> None:
        super().__init__()
        self.conv = nn.Conv2d(3, 3, 3, padding=1)
        self.bn1 = nn.BatchNorm2d(3)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        raw = self.conv(x)
        return self.bn1(raw) + raw


def test_the_check_leaves_the_callers_module_in_its_mode(mobilenet_regnet):
    mobilenet_regnet.train()
    try:
        fold_batch_norms(mobilenet_regnet, example_input=torch.rand(1, 4, 64, 64))
        assert mobilenet_regnet.training
    finally:
        mobilenet_regnet.eval()


def test_a_block_that_does_not_match_its_table_entry_runs_unfolded_with_a_warning():
    block = _trained_looking(ConvBnAct())
    image = torch.rand(1, 3, 16, 16)
    with pytest.warns(UserWarning, match="running it unfolded"):
        result = fold_batch_norms(block, example_input=image)
    assert isinstance(result.bn1, nn.BatchNorm2d) and result is not block
    with torch.no_grad():
        torch.testing.assert_close(result(image), block(image))


def test_the_detector_runs_a_folded_copy_with_the_same_detections(mobilenet_regnet):
    localizer = build_localizer(kind="locnet_lite")
    detector = GraspPointDetector(mobilenet_regnet, localizer, size=64, channels="rgbd")
    assert not any(isinstance(m, nn.BatchNorm2d) for m in detector.model.modules())
    assert any(isinstance(m, nn.BatchNorm2d) for m in mobilenet_regnet.modules())
    state = torch.random.get_rng_state()
    GraspPointDetector(mobilenet_regnet, localizer, size=64, channels="rgbd")
    assert torch.equal(torch.random.get_rng_state(), state)   # the fold check does not draw from the global RNG
    image = torch.rand(1, 4, 64, 96)
    with torch.no_grad():
        outputs, heatmap = run_network(mobilenet_regnet, localizer, image)
        detector_outputs, detector_heatmap = detector.forward(image)
    torch.testing.assert_close(detector_heatmap, heatmap, atol=1e-4, rtol=1e-3)
    torch.testing.assert_close(detector_outputs["direction"], outputs["direction"], atol=1e-4, rtol=1e-3)
