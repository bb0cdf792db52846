"""Peaks, angle read-out and the training-free voting localizer."""

from __future__ import annotations

import math

import pytest
import torch

from training.localization import DistanceGate, VotingLocalizer, build_localizer, detect_peaks, peak_map, read_angles
from training.localization.peaks import gaussian_kernel1d
from training.targets import make_targets


def _blob(heatmap, x, y, value, sigma=1.5):
    ys, xs = torch.meshgrid(torch.arange(heatmap.shape[-2], dtype=torch.float32),
                            torch.arange(heatmap.shape[-1], dtype=torch.float32), indexing="ij")
    heatmap[0, 0] += value * torch.exp(-((xs - x) ** 2 + (ys - y) ** 2) / (2 * sigma**2))


def test_peaks_on_a_hand_made_heatmap():
    heatmap = torch.zeros(1, 1, 60, 80)
    _blob(heatmap, 20, 30, 1.0)
    _blob(heatmap, 50, 10, 0.6)
    _blob(heatmap, 55, 12, 0.3)  # within the 11x11 window of the stronger blob: suppressed
    _blob(heatmap, 70, 45, 0.1)  # below threshold
    _blob(heatmap, 2, 50, 1.0)  # inside the 5 px border
    heatmap[0, 0, 5, 60] = -5.0  # negative values are clipped by the ReLU
    (points, scores), = detect_peaks(heatmap, threshold=0.2)
    assert points.tolist() == [[20.0, 30.0], [50.0, 10.0]]
    assert scores[0] > scores[1] > 0.2
    (points, _), = detect_peaks(heatmap, threshold=0.2, border=0)
    assert [2.0, 50.0] in points.tolist()


def test_plateau_gives_one_peak_and_batch_items_are_independent():
    heatmap = torch.zeros(2, 1, 40, 40)
    heatmap[0, 0, 18:21, 18:22] = 1.0  # flat top, even width: blur leaves a 2-pixel plateau
    results = detect_peaks(heatmap, threshold=0.1, blur_sigma=0.0)
    assert len(results) == 2
    assert results[0][0].shape == (1, 2)
    assert results[1][0].shape == (0, 2) and results[1][1].shape == (0,)


def _reference_peaks(heatmap, threshold, window, border, sigma):
    """The paper's decoding written the plain way: conv2d blur, max_pool2d, a border mask."""
    kernel = gaussian_kernel1d(sigma) if sigma > 0 else None
    smooth = torch.relu(heatmap)
    if kernel is not None:
        radius = kernel.numel() // 2
        smooth = torch.nn.functional.conv2d(smooth, kernel.view(1, 1, 1, -1), padding=(0, radius))
        smooth = torch.nn.functional.conv2d(smooth, kernel.view(1, 1, -1, 1), padding=(radius, 0))
    local_max = torch.nn.functional.max_pool2d(smooth, window, 1, window // 2)
    peaks = (smooth >= local_max) & (smooth > 0)
    height, width = smooth.shape[-2:]
    inside = torch.zeros_like(peaks)
    inside[..., border:height - border, border:width - border] = True
    return smooth, peaks & inside, peaks & inside & (smooth >= threshold)


@pytest.mark.parametrize("shape,window,border,sigma", [((2, 1, 37, 53), 11, 5, 1.0), ((1, 1, 20, 31), 3, 0, 0.0),
                                                        ((1, 1, 9, 12), 5, 4, 2.0), ((1, 1, 8, 8), 3, 4, 1.0),
                                                        ((1, 1, 6, 30), 7, 5, 1.0)])
def test_peak_map_and_detect_peaks_match_the_plain_reference(shape, window, border, sigma):
    torch.manual_seed(0)
    heatmap = torch.rand(shape) ** 4 - 0.05   # negatives, many small maxima
    heatmap[..., 2:4, 2:4] = 0.7              # a plateau (blur off) near the border
    smooth, mask = peak_map(heatmap, window, border, sigma)
    ref_smooth, ref_mask, ref_detected = _reference_peaks(heatmap, 0.3, window, border, sigma)
    assert torch.allclose(smooth, ref_smooth, atol=1e-6)
    assert mask.shape == heatmap.shape and torch.equal(mask > 0, ref_mask)
    for item, (points, scores) in enumerate(detect_peaks(heatmap, 0.3, window, border, sigma)):
        rows, cols = torch.nonzero(ref_detected[item, 0], as_tuple=True)
        kept = {(int(x), int(y)) for x, y in points.tolist()}
        assert kept <= set(zip(cols.tolist(), rows.tolist()))
        values = ref_smooth[item, 0]
        for x, y in zip(cols.tolist(), rows.tolist()):   # a dropped one is a plateau twin of a kept one
            assert (x, y) in kept or any(max(abs(kx - x), abs(ky - y)) <= window // 2 and values[ky, kx] == values[y, x]
                                         for kx, ky in kept)
        assert torch.all(scores[:-1] >= scores[1:])


class _PeakMap(torch.nn.Module):
    def forward(self, heatmap):
        return peak_map(heatmap)


def test_peak_map_is_exportable():
    heatmap = torch.rand(1, 1, 32, 48)
    exported = torch.export.export(_PeakMap(), (heatmap,), strict=False)
    for a, b in zip(exported.module()(heatmap), peak_map(heatmap)):
        assert torch.equal(a, b)


def test_read_angles_at_points():
    theta = torch.tensor([0.3, -2.5])
    orientation = torch.zeros(1, 2, 20, 30)
    orientation[0, 0, 4, 7], orientation[0, 1, 4, 7] = math.sin(theta[0]), math.cos(theta[0])
    orientation[0, 0, 15, 29], orientation[0, 1, 15, 29] = math.sin(theta[1]), math.cos(theta[1])
    angles = read_angles(orientation, [torch.tensor([[7.2, 3.6], [31.0, 15.0]])])  # rounded; clamped
    torch.testing.assert_close(angles[0], theta)
    assert read_angles(orientation, [torch.zeros((0, 2))])[0].shape == (0,)
    with pytest.raises(ValueError, match="point sets"):
        read_angles(orientation, [])


def test_voting_finds_corners_of_an_exact_field():
    corners = torch.tensor([[20.0, 25.0], [70.0, 40.0], [45.0, 70.0]])
    targets = make_targets(corners, torch.zeros(3), (100, 96))
    localizer = build_localizer("voting")
    heatmap = localizer(targets["direction"][None])
    assert heatmap.shape == (1, 1, 96, 100)
    (points, scores), = detect_peaks(heatmap, threshold=0.5)
    assert sorted(points.tolist()) == sorted(corners.tolist())
    assert float(scores.min()) > 0.9
    assert all(not p.requires_grad for p in localizer.buffers())


def test_voting_ignores_uniform_flow():
    field = torch.zeros(1, 2, 64, 64)
    field[:, 0] = 1.0  # everything points right: no sink anywhere inside
    heatmap = VotingLocalizer(radius=8)(field)
    assert float(heatmap[..., 12:-12, 12:-12].abs().max()) < 1e-5


def test_build_localizer_errors():
    with pytest.raises(ValueError, match="localizer.kind='hough'"):
        build_localizer("hough")
    with pytest.raises(ValueError, match="no checkpoint"):
        build_localizer("voting", checkpoint="x.pt")
    with pytest.raises(FileNotFoundError, match="make train-locnet"):
        build_localizer("locnet", checkpoint="/nonexistent/locnet.pt")


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["voting", "locnet", "locnet_lite", "gated voting"])
def test_localizer_and_peak_map_export_to_onnx_and_match(kind, tmp_path):
    import warnings

    ort = pytest.importorskip("onnxruntime")

    class Dense(torch.nn.Module):
        def __init__(self, localizer):
            super().__init__()
            self.localizer = localizer

        def forward(self, direction):
            return peak_map(self.localizer(direction))

    gated = kind.startswith("gated ")
    module = Dense(build_localizer(kind.removeprefix("gated "), distance_gate=4.0 if gated else 0.0)).eval()
    field = torch.randn(1, 3 if gated else 2, 64, 96)
    path = tmp_path / "localizer.onnx"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.onnx.export(module, (field,), str(path), dynamo=False, input_names=["direction"])
    session = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    smooth, peaks = session.run(None, {"direction": field.numpy()})
    with torch.no_grad():
        expected_smooth, expected_peaks = module(field)
    assert abs(smooth - expected_smooth.numpy()).max() < 1e-5
    assert (peaks == expected_peaks.numpy()).mean() > 0.999


def test_window_max_equals_max_pool_for_every_odd_window_and_small_maps():
    import torch.nn.functional as F

    from training.localization.peaks import window_max

    generator = torch.Generator().manual_seed(0)
    for shape in [(1, 1, 64, 120), (2, 1, 17, 9), (1, 1, 5, 5)]:
        heatmap = torch.rand(*shape, generator=generator)
        heatmap[0, 0, 0, :3] = 5.0   # a plateau at the border
        for window in (1, 3, 5, 9, 11, 13, 21):   # 21 spans more than the 5x5 map
            expected = F.max_pool2d(heatmap, window, stride=1, padding=window // 2)
            assert torch.equal(window_max(heatmap, window), expected), (shape, window)


def test_distance_gate_leaves_near_pixels_alone_and_damps_by_the_predicted_distance():
    """Factor 1 wherever the regressor puts a corner within free_px somewhere in the
    window; elsewhere exp(-strength * (d - log10(1 + free_px))), d the predicted log10(R + 1)."""
    gate = DistanceGate(VotingLocalizer(), strength=4.0, free_px=2.0, window=9)
    log_distance = torch.full((1, 1, 40, 60), 1.5)
    log_distance[0, 0, 20, 30] = 0.2  # the regressor's minimum at a corner: R = 0.6 px
    factors = gate.gate(log_distance)
    assert torch.all(factors[0, 0, 16:25, 26:35] == 1.0)  # the 9x9 window around the minimum
    expected = math.exp(-4.0 * (1.5 - math.log10(3.0)))
    assert factors[0, 0, 20, 35].item() == pytest.approx(expected, rel=1e-5)
    assert factors[0, 0, 0, 0].item() == pytest.approx(expected, rel=1e-5)


def test_distance_gate_drops_a_false_sink_the_regressor_calls_far_and_keeps_the_true_corner():
    """Two perfect sinks in the unit-vector channels; the log-distance channel agrees with
    one and says the other is 100 px from any corner: only that one loses its detection."""
    corners = torch.tensor([[20.0, 24.0], [70.0, 30.0]])
    field = make_targets(corners, torch.zeros(2), (96, 64))["direction"][None]
    true_log_distance = make_targets(corners[:1], torch.zeros(1), (96, 64))["direction"][None, 2:3]
    field = torch.cat([field[:, :2], true_log_distance], dim=1)  # corner 2 is a sink the regressor calls far
    plain = detect_peaks(build_localizer("voting")(field), threshold=0.5)[0]
    gated = detect_peaks(build_localizer("voting", distance_gate=4.0)(field), threshold=0.5)[0]
    assert len(plain[0]) == 2
    assert len(gated[0]) == 1
    assert gated[0][0].tolist() == pytest.approx([20.0, 24.0], abs=1.0)


def test_distance_gate_errors_name_the_setting():
    with pytest.raises(ValueError, match="distance_gate must be >= 0"):
        build_localizer("voting", distance_gate=-1.0)
    with pytest.raises(ValueError, match="window must be an odd"):
        build_localizer("voting", distance_gate=4.0, gate_window=4)
    with pytest.raises(ValueError, match=r"full direction output \(B, 3, H, W\)"):
        build_localizer("voting", distance_gate=4.0)(torch.zeros(1, 2, 16, 16))


def test_folding_batch_norms_keeps_locnet_and_leaves_the_original():
    """The detector runs a copy of its localizer with every BatchNorm merged into the
    convolution before it (transposed ones included): the heatmap is the same to float
    rounding, the caller's module keeps its BatchNorms, and no BatchNorm is left."""
    from torch import nn

    from training.inference import GraspPointDetector, run_network
    from training.localization.locnet import LocNet
    from training.models import build_dense_regnet
    from training.models.batchnorm_folding import fold_batch_norms

    torch.manual_seed(0)
    locnet = LocNet()
    for module in locnet.modules():  # running statistics far from the identity, as after training
        if isinstance(module, nn.BatchNorm2d):
            module.running_mean.uniform_(-0.5, 0.5)
            module.running_var.uniform_(0.5, 2.0)
            module.weight.data.uniform_(0.5, 1.5)
            module.bias.data.uniform_(-0.2, 0.2)
    gate = DistanceGate(locnet.eval(), strength=4.0)
    folded = fold_batch_norms(gate)
    assert not any(isinstance(m, nn.BatchNorm2d) for m in folded.modules())
    assert sum(isinstance(m, nn.BatchNorm2d) for m in gate.modules()) == 12
    field = torch.randn(2, 3, 40, 56)
    with torch.no_grad():
        expected = gate(field)
        torch.testing.assert_close(folded(field), expected, atol=1e-5, rtol=1e-4)
        torch.testing.assert_close(folded(field.contiguous(memory_format=torch.channels_last)), expected,
                                   atol=1e-5, rtol=1e-4)
    model = build_dense_regnet("test_convnext", in_channels=3, pyramid_channels=32, segmentation_channels=32).eval()
    detector = GraspPointDetector(model, gate, size=64, channels="rgb")
    assert detector.localizer is not gate and sum(isinstance(m, nn.BatchNorm2d) for m in gate.modules()) == 12
    image = torch.rand(1, 3, 64, 96)
    with torch.no_grad():
        _, heatmap = run_network(model, gate, image)
        _, detector_heatmap = detector.forward(image)
    torch.testing.assert_close(detector_heatmap, heatmap, atol=1e-5, rtol=1e-4)
