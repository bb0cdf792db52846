"""Test-time flips and unit directions: the averaged fields mirror with the image, the
vectors keep their angles, and a detector file carries the flips its threshold was picked with."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from pipeline_helpers import one_step_checkpoint, single_thread  # noqa: F401

from pipeline.stages import release_state
from training.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from training.inference import GraspPointDetector
from training.localization import DistanceGate, LocNet, UnitDirections, build_localizer
from training.localization.unit_directions import unit_vectors
from training.models import build_dense_regnet
from training.models.flip_average import FlipAveragedRegNet, check_flips, mirror_back

pytestmark = pytest.mark.usefixtures("single_thread")


@pytest.fixture(scope="module")
def regnet():
    torch.manual_seed(0)
    return build_dense_regnet("test_convnext", in_channels=4, pyramid_channels=32, segmentation_channels=32).eval()


def _mirror(outputs: dict[str, torch.Tensor], dims: tuple[int, ...]) -> dict[str, torch.Tensor]:
    return {name: mirror_back(field, dims) for name, field in outputs.items()}


@pytest.mark.parametrize("flips, symmetries", [(2, [(3,)]), (4, [(3,), (2,), (2, 3)])])
def test_averaged_fields_mirror_with_the_image(regnet, flips, symmetries):
    """Averaged over a group of flips, the fields of a mirrored image are the mirrored fields
    (x components change sign with a left-right flip, y components with an up-down one). The
    network alone does not have this symmetry, so the check sees a wrong sign or axis."""
    image = torch.rand(1, 4, 64, 96, generator=torch.Generator().manual_seed(1))
    averaged = FlipAveragedRegNet(regnet, flips)
    with torch.no_grad():
        plain, fields = regnet(image), averaged(image)
        for dims in symmetries:
            mirrored = averaged(torch.flip(image, dims))
            for name, expected in _mirror(fields, dims).items():
                torch.testing.assert_close(mirrored[name], expected, rtol=1e-4, atol=1e-5)
            unsymmetric = regnet(torch.flip(image, dims))["direction"]
            assert not torch.allclose(unsymmetric, _mirror(plain, dims)["direction"], atol=1e-3)
    assert set(fields) == {"direction", "orientation"} and fields["direction"].shape == (1, 3, 64, 96)


def test_one_flip_is_the_network_itself(regnet):
    image = torch.rand(2, 4, 32, 32)
    with torch.no_grad():
        for name, field in FlipAveragedRegNet(regnet, 1)(image).items():
            assert torch.equal(field, regnet(image)[name])


@pytest.mark.parametrize("flips", [0, 3, 8, "4"])
def test_unknown_flip_counts_are_refused_by_name(flips):
    with pytest.raises(ValueError, match="test_time_flips must be one of"):
        check_flips(flips)


def test_unit_directions_keep_the_angles_and_the_distance_channel():
    x, y = [3.0, 0.0, -0.2, 0.0, 1e-9], [4.0, 2.0, 0.0, 0.0, 0.0]  # lengths 5, 2, 0.2, 0, 1e-9
    direction = torch.tensor([x, y, [0.5, 1.0, 1.5, 2.0, 2.5]]).view(1, 3, 5, 1)
    unit = unit_vectors(direction)
    lengths = torch.linalg.vector_norm(unit[:, :2], dim=1)[0, :, 0]
    torch.testing.assert_close(lengths[:3], torch.ones(3))
    assert float(lengths[3]) == 0.0 and float(lengths[4]) < 1e-2  # no direction: nothing made up
    angles = torch.atan2(unit[:, 1], unit[:, 0])[0, :3, 0]
    torch.testing.assert_close(angles, torch.atan2(direction[:, 1], direction[:, 0])[0, :3, 0])
    assert torch.equal(unit[:, 2], direction[:, 2])


def test_unit_vectors_keep_the_fields_memory_layout_and_locnet_reads_either():
    """DenseRegNet's field is NHWC; an NCHW copy made LocNet 1.8x slower (59 against 33 ms)."""
    field = torch.randn(1, 3, 48, 64, generator=torch.Generator().manual_seed(3))
    nhwc = field.contiguous(memory_format=torch.channels_last)
    for direction in (nhwc, nhwc[:, :2]):
        unit = unit_vectors(direction)
        assert unit.is_contiguous(memory_format=torch.channels_last)
        torch.testing.assert_close(unit, unit_vectors(direction.contiguous()))
    locnet = build_localizer(kind="locnet")
    with torch.no_grad():
        torch.testing.assert_close(locnet(nhwc), locnet(field), atol=1e-5, rtol=1e-4)


def test_the_localizer_reads_unit_vectors_inside_the_distance_gate():
    localizer = build_localizer(kind="locnet", distance_gate=8.0, unit_directions=True)
    assert isinstance(localizer, DistanceGate) and isinstance(localizer.localizer, UnitDirections)
    assert isinstance(localizer.localizer.localizer, LocNet)
    plain = build_localizer(kind="locnet", distance_gate=8.0)
    field = torch.randn(1, 3, 32, 32, generator=torch.Generator().manual_seed(2))
    with torch.no_grad():
        torch.testing.assert_close(localizer(field), plain(unit_vectors(field)))


def test_a_detector_file_runs_the_flips_its_threshold_was_picked_with(tmp_path):
    run = one_step_checkpoint(tmp_path / "run")
    assert GraspPointDetector.from_checkpoint(run).test_time_flips == 1  # a training run: the plain network
    shipped = tmp_path / "detector.pt"
    save_checkpoint(shipped, release_state(load_checkpoint(run), 0.2, {"name": "demo"}, half=False,
                                           test_time_flips=4))
    detector = GraspPointDetector.from_checkpoint(shipped)
    assert detector.test_time_flips == 4 and isinstance(detector.model, FlipAveragedRegNet)
    rgb = np.random.default_rng(0).integers(0, 255, (48, 64, 3), dtype=np.uint8)
    depth = np.full((48, 64), 900.0, np.float32)
    detections = detector.predict(rgb, depth)
    assert detections.points.shape[1] == 2 and len(detections) == len(detections.scores)
    plain = GraspPointDetector.from_checkpoint(shipped, test_time_flips=1)
    assert plain.test_time_flips == 1 and not isinstance(plain.model, FlipAveragedRegNet)
    state = torch.load(shipped, weights_only=True)
    state["config"]["inference"]["test_time_flips"] = 3
    torch.save(state, tmp_path / "bad.pt")
    with pytest.raises(CheckpointError, match="inference.test_time_flips"):
        GraspPointDetector.from_checkpoint(tmp_path / "bad.pt")


def test_an_onnx_export_holds_the_flips(tmp_path):
    """The exported graph averages the mirrored passes itself, so the ONNX backend (which
    runs it with no flips on the Python side) gives the torch detector's fields."""
    from training.inference import OnnxDenseRegNet

    run = one_step_checkpoint(tmp_path / "run")
    shipped = tmp_path / "detector.pt"
    save_checkpoint(shipped, release_state(load_checkpoint(run), 0.2, {"name": "demo"}, half=False,
                                           test_time_flips=4))
    detector = GraspPointDetector.from_checkpoint(shipped)
    path = detector.export_onnx(tmp_path / "detector.onnx")
    image = torch.rand(1, 4, 64, 96, generator=torch.Generator().manual_seed(3))
    expected, expected_heatmap = detector.forward(image)
    got, heatmap = OnnxDenseRegNet(path)(image)
    for name in ("direction", "orientation"):
        torch.testing.assert_close(got[name], expected[name], atol=1e-4, rtol=1e-4)
    torch.testing.assert_close(heatmap, expected_heatmap, atol=1e-4, rtol=1e-4)
    onnx_detector = GraspPointDetector.from_checkpoint(shipped, backend="onnx", onnx_path=path)
    assert onnx_detector.test_time_flips == 1
    same = GraspPointDetector.from_checkpoint(shipped, backend="onnx", onnx_path=path, test_time_flips=4)
    assert same.test_time_flips == 1  # the graph runs the 4 flips itself
    with pytest.raises(CheckpointError, match="its ONNX graph runs the 4 flips"):
        GraspPointDetector.from_checkpoint(shipped, backend="onnx", onnx_path=path, test_time_flips=1)
