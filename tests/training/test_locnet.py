"""LocNet: architecture size, synthetic fields, the shipped checkpoint and the training entry point."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from hydra import compose, initialize_config_dir

from training.localization import (
    DEFAULT_LOCNET_CHECKPOINT,
    DEFAULT_LOCNET_LITE_CHECKPOINT,
    LocNet,
    build_localizer,
    load_locnet,
)
from training.localization.locnet import upsample_logits
from training.localization.locnet_data import FieldSpec, centre_heatmap, make_field_sample, make_training_batch
from training.localization.locnet_train import evaluate_heatmaps, localize_fields, run
from training.localization.peaks import blur

CONF = Path(__file__).resolve().parents[2] / "conf"


def test_architecture_has_about_0_2m_parameters_and_any_size_works():
    model = LocNet()
    assert 180_000 <= sum(p.numel() for p in model.parameters()) <= 220_000
    assert model(torch.rand(1, 2, 50, 70)).shape == (1, 1, 50, 70)
    assert model(torch.rand(1, 3, 64, 64)).shape == (1, 1, 64, 64)  # log-distance channel ignored
    with pytest.raises(ValueError, match="direction field"):
        model(torch.rand(1, 1, 64, 64))
    assert LocNet(**model.config()).config() == model.config()


def test_lite_architecture_stops_at_half_resolution_and_keeps_any_size():
    model = LocNet(dilated_channels=16, decoder_channels=(32, 16, 8), output_stride=2)
    assert len(model.decoder) == 3
    assert sum(p.numel() for p in model.parameters()) < 0.6 * sum(p.numel() for p in LocNet().parameters())
    assert model(torch.rand(1, 2, 50, 70)).shape == (1, 1, 50, 70)
    assert model(torch.rand(2, 3, 64, 96)).shape == (2, 1, 64, 96)
    assert LocNet(**model.config()).config() == model.config()
    with pytest.raises(ValueError, match="3 decoder widths"):
        LocNet(output_stride=2)  # the paper's four widths
    with pytest.raises(ValueError, match="output_stride"):
        LocNet(output_stride=8, decoder_channels=(32,))


def test_a_unit_input_locnet_reads_directions_not_lengths():
    """DenseRegNet's vectors shrink where it is unsure; a unit_input LocNet sees the same
    field whatever the lengths, and an empty ("no field") region stays empty."""
    model = LocNet(dilated_channels=16, decoder_channels=(32, 16, 8), output_stride=2, unit_input=True).eval()
    generator = torch.Generator().manual_seed(0)
    field = torch.nn.functional.normalize(torch.randn(1, 2, 64, 96, generator=generator), dim=1)
    gain = 0.2 + torch.rand(1, 1, 64, 96, generator=generator)
    with torch.no_grad():
        torch.testing.assert_close(model(field * gain), model(field), atol=1e-5, rtol=1e-5)
        twin = LocNet(**{**model.config(), "unit_input": False}).eval()
        twin.load_state_dict(model.state_dict())
        empty = torch.zeros(1, 2, 64, 96)
        torch.testing.assert_close(model(empty), twin(empty))
        assert not torch.allclose(model(field * 0.5), twin(field * 0.5))


@pytest.mark.parametrize("factor", [2, 4])
def test_upsampled_logits_keep_low_resolution_pixels_on_their_full_resolution_pixels(factor):
    """Low-resolution pixel j sits on full-resolution pixel factor * j (LocNet's strided
    convolutions keep kernel centres on the input grid), so a peak must not move."""
    logits = torch.zeros(1, 1, 5, 7)
    logits[0, 0, 1, 3] = 1.0
    logits[0, 0, 4, 6] = 2.0  # the last row and column: replicated, not extrapolated
    up = upsample_logits(logits, factor)
    assert up.shape == (1, 1, 5 * factor, 7 * factor)
    assert float(up[0, 0, factor, 3 * factor]) == 1.0
    assert float(up[0, 0, 4 * factor:, 6 * factor:].min()) == 2.0
    torch.testing.assert_close(up[0, 0, ::factor, ::factor], logits[0, 0])
    midway = float(up[0, 0, factor + factor // 2, 3 * factor])  # half-way between rows 1 and 2
    assert midway == pytest.approx(0.5)


def test_field_samples_are_a_pure_function_of_seed_and_index():
    spec = FieldSpec(height=128, width=128, min_objects=3, max_objects=6)
    a, b, c = make_field_sample(3, 7, spec), make_field_sample(3, 7, spec), make_field_sample(3, 8, spec)
    assert torch.equal(a.field, b.field) and torch.equal(a.centres, b.centres)
    assert not torch.equal(a.field, c.field)
    assert 3 <= a.centres.shape[0] <= 6 and a.field.shape == (2, 128, 128)
    fields, targets = make_training_batch(3, 0, 2, 64, spec)
    assert fields.shape == (8, 2, 64, 64) and targets.shape == (8, 1, 64, 64)


def test_centre_heatmap_equals_blurred_boxes():
    centres = torch.tensor([[10.0, 12.0], [30.2, 2.4], [0.0, 39.0]])  # two near the border
    heatmap = centre_heatmap(centres, (50, 40))
    pad = 10  # blur on a canvas larger than the image, then crop: border blobs keep their shape
    boxes = torch.zeros(1, 1, 40 + 2 * pad, 50 + 2 * pad)
    for x, y in [(10, 12), (30, 2), (0, 39)]:
        boxes[0, 0, pad + y - 2:pad + y + 3, pad + x - 2:pad + x + 3] = 1.0
    lone = torch.zeros(1, 1, 21, 21)
    lone[0, 0, 8:13, 8:13] = 1.0
    expected = (blur(boxes, 2.0) / blur(lone, 2.0).max())[0, :, pad:-pad, pad:-pad]
    torch.testing.assert_close(heatmap, expected, atol=1e-6, rtol=1e-5)
    assert float(heatmap[0, 39, 0]) == pytest.approx(1.0)
    assert float(heatmap[0, 12, 10]) == pytest.approx(1.0)


SHIPPED = pytest.mark.parametrize("kind, checkpoint", [("locnet", DEFAULT_LOCNET_CHECKPOINT),
                                                       ("locnet_lite", DEFAULT_LOCNET_LITE_CHECKPOINT)])


@SHIPPED
def test_shipped_checkpoint_localizes_rectangle_centres_on_a_fresh_field(kind, checkpoint):
    payload = torch.load(checkpoint, weights_only=True)
    assert checkpoint.stat().st_size < 2_000_000
    localizer = build_localizer(kind)
    assert not any(p.requires_grad for p in localizer.parameters()) and not localizer.training
    samples = [make_field_sample(424242, i, FieldSpec(height=256, width=256, min_objects=3, max_objects=12))
               for i in range(3)]
    metrics = evaluate_heatmaps(localize_fields(localizer, samples), samples, payload["metrics"]["threshold"])
    assert metrics["f1"] >= 0.8, metrics


@SHIPPED
def test_shipped_checkpoint_finds_towel_corners_in_a_whole_image_field(kind, checkpoint):
    from training.localization import detect_peaks
    from training.targets import make_targets

    corners = torch.tensor([[100.0, 120.0], [300.0, 90.0], [320.0, 330.0], [110.0, 310.0]])
    field = make_targets(corners, torch.zeros(4), (416, 384))["direction"]  # DenseRegNet's ideal output
    with torch.no_grad():
        (points, _), = detect_peaks(build_localizer(kind)(field[None]), threshold=0.5)
    assert sorted(points.tolist()) == sorted(corners.tolist())


def test_corrupt_checkpoint_names_the_file(tmp_path):
    bad = tmp_path / "locnet.pt"
    bad.write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match="locnet.pt"):
        load_locnet(bad)
    torch.save({"format": "something else"}, bad)
    with pytest.raises(ValueError, match="not a LocNet checkpoint"):
        load_locnet(bad)


@pytest.mark.slow
def test_training_entry_point_writes_a_loadable_checkpoint(tmp_path):
    out = tmp_path / "locnet.pt"
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose(config_name="locnet", overrides=[
            f"out={out}", "max_steps=3", "max_minutes=1", "fields_per_step=1", "crop=64", "num_workers=0",
            "eval_fields=2", "checkpoint_every=2", "fields.height=64", "fields.width=64", "fields.min_objects=2",
            "fields.max_objects=4"])
    card = run(cfg)
    assert card["steps"] == 3
    model = load_locnet(out)
    assert isinstance(model, LocNet)
    payload = torch.load(out, weights_only=True)
    assert set(payload) >= {"state_dict", "config", "metrics", "format"}
    assert out.with_suffix(".json").is_file()
    assert not out.with_name(out.name + ".resume.pt").exists()


def test_config_typo_is_a_clear_error():
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"), pytest.raises(Exception, match="max_minuts"):
        compose(config_name="locnet", overrides=["max_minuts=3"])
