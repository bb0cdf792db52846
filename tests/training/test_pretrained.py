"""Shipped detectors: the registry, SHA-256 checks, the release cut and predict's default."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch
from pipeline_helpers import make_trainer, one_step_checkpoint, single_thread  # noqa: F401

from pipeline.stages import release_state
from training.checkpoint import load_checkpoint, save_checkpoint
from training.inference import GraspPointDetector, pretrained_onnx
from training.predict import InputImage, pretrained_name
from training.pretrained import (
    REGISTRY_FORMAT,
    PretrainedError,
    pretrained_checkpoint,
    read_registry,
    sha256_of,
)

pytestmark = pytest.mark.usefixtures("single_thread")


@pytest.fixture(scope="module")
def run_checkpoint(tmp_path_factory):
    return one_step_checkpoint(tmp_path_factory.mktemp("pretrained"))


def _ship(folder, run_checkpoint, threshold=0.37):
    state = release_state(load_checkpoint(run_checkpoint), threshold, {"name": "rgbd", "version": 1})
    save_checkpoint(folder / "detector_rgbd_v1.pt", state)
    entry = {"checkpoint": "detector_rgbd_v1.pt", "sha256": sha256_of(folder / "detector_rgbd_v1.pt")}
    (folder / "detectors.json").write_text(json.dumps({"format": REGISTRY_FORMAT, "detectors": {"rgbd": entry}}))
    return folder / "detector_rgbd_v1.pt"


def test_a_release_keeps_float16_weights_and_the_threshold_and_drops_the_training_state(tmp_path, run_checkpoint):
    shipped = _ship(tmp_path, run_checkpoint)
    state = torch.load(shipped, weights_only=True)
    trained = torch.load(run_checkpoint, weights_only=True)["model"]
    assert not {"optimizer", "scheduler", "rng", "loss"} & set(state)
    assert state["config"]["trainer"]["peak_threshold"] == pytest.approx(0.37)
    assert state["release"]["weights"] == "float16"
    for name, value in state["model"].items():   # floats halved, integer buffers (BatchNorm counts) exact
        assert value.dtype == (torch.float16 if trained[name].is_floating_point() else trained[name].dtype), name
    assert shipped.stat().st_size < 0.6 * run_checkpoint.stat().st_size
    detector = GraspPointDetector.from_checkpoint(shipped, localizer="voting")
    assert detector.threshold == pytest.approx(0.37)
    loaded = detector.model.state_dict()
    for name, value in trained.items():   # loading casts back: float32 parameters holding the rounded values
        assert loaded[name].dtype == value.dtype, name
        torch.testing.assert_close(loaded[name], value.half().to(value.dtype) if value.is_floating_point() else value)
    original = GraspPointDetector.from_checkpoint(run_checkpoint, localizer="voting")
    rgb, depth = np.full((48, 64, 3), 128, np.uint8), np.full((48, 64), 800.0, np.float32)
    image = detector.preprocess(rgb, depth)
    out_a, heat_a = detector.forward(image)
    out_b, heat_b = original.forward(image)
    torch.testing.assert_close(heat_a, heat_b, atol=2e-2, rtol=0)   # the same model, to float16 rounding


def test_the_registry_refuses_a_changed_file_and_names_what_is_shipped(tmp_path, run_checkpoint):
    shipped = _ship(tmp_path, run_checkpoint)
    assert pretrained_checkpoint("rgbd", tmp_path) == shipped
    assert set(read_registry(tmp_path)) == {"rgbd"}
    with pytest.raises(PretrainedError, match=r"no pretrained detector 'rgb'.*shipped: rgbd"):
        pretrained_checkpoint("rgb", tmp_path)
    data = bytearray(shipped.read_bytes())
    data[len(data) // 2] ^= 0xFF
    shipped.write_bytes(bytes(data))
    with pytest.raises(PretrainedError, match=r"detector_rgbd_v1\.pt: SHA-256 .* does not match"):
        pretrained_checkpoint("rgbd", tmp_path)
    (tmp_path / "detectors.json").write_text("{")
    with pytest.raises(PretrainedError, match="detectors.json: not a readable detector registry"):
        read_registry(tmp_path)


def test_plain_pretrained_picks_rgbd_only_when_every_image_has_depth(tmp_path):
    with_depth = InputImage("a.jpg", tmp_path / "a.jpg", tmp_path / "a.npy", None)
    without = InputImage("b.jpg", tmp_path / "b.jpg", None, None)
    assert pretrained_name("pretrained", [with_depth]) == "rgbd"
    assert pretrained_name("pretrained", [with_depth, without]) == "rgb"
    assert pretrained_name("pretrained:rgbd", [without]) == "rgbd"
    assert pretrained_name("runs/demo/train/last.pt", [with_depth]) is None


# -- the detectors this repository ships (assets/detectors.json) ----------------------------


def _towel_photo():
    """A light towel-like quadrilateral on a wooden-brown table, 640x360 (a 16:9 frame)."""
    from PIL import Image, ImageDraw

    image = Image.new("RGB", (640, 360), (120, 85, 60))
    ImageDraw.Draw(image).polygon([(240, 110), (420, 95), (440, 250), (230, 265)], fill=(235, 232, 225))
    return image


def test_the_onnx_graph_is_exported_once_into_the_cache(tmp_path, run_checkpoint):
    (tmp_path / "assets").mkdir()
    _ship(tmp_path / "assets", run_checkpoint)
    graph = pretrained_onnx("rgbd", tmp_path / "assets", cache=tmp_path / "cache")
    assert graph.parent == tmp_path / "cache" and graph.stat().st_size > 0
    assert sha256_of(tmp_path / "assets" / "detector_rgbd_v1.pt")[:16] in graph.name   # a new release, a new graph
    first = graph.stat().st_mtime_ns
    assert pretrained_onnx("rgbd", tmp_path / "assets", cache=tmp_path / "cache").stat().st_mtime_ns == first
    assert not list((tmp_path / "cache").glob(".*tmp"))


def test_both_detectors_are_shipped_intact_under_5_mib_and_their_onnx_agrees(tmp_path, monkeypatch):
    from dataset_contract.resources import assets_dir

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))   # the ONNX export goes to a throwaway cache
    registry = read_registry()
    assert set(registry) == {"rgb", "rgbd"}
    for record in registry.values():   # the repository's limit on a tracked file
        assert (assets_dir() / record["checkpoint"]).stat().st_size < 5 * 2**20
    rgb = np.asarray(_towel_photo())
    depth = np.full(rgb.shape[:2], 900.0, np.float32)
    depth[95:265, 230:440] = 895.0   # the towel a few millimetres above the table
    for name in ("rgb", "rgbd"):
        entry_depth = depth if name == "rgbd" else None
        torch_detector = GraspPointDetector.from_pretrained(name)
        onnx_detector = GraspPointDetector.from_pretrained(name, backend="onnx")
        assert torch_detector.channels == name and 0 < torch_detector.threshold < 1
        a, b = torch_detector.predict(rgb, entry_depth), onnx_detector.predict(rgb, entry_depth)
        assert len(a) == len(b)
        np.testing.assert_allclose(a.points, b.points, atol=0.5)
        np.testing.assert_allclose(a.scores, b.scores, atol=1e-3)


def test_predict_on_a_photo_runs_the_shipped_rgb_detector_by_default(tmp_path):
    import os
    import subprocess
    import sys

    _towel_photo().save(tmp_path / "photo.jpg")
    done = subprocess.run([sys.executable, "-m", "training.predict", "input=photo.jpg"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=300, env={**os.environ, "HF_HUB_OFFLINE": "1"})
    assert done.returncode == 0, done.stderr[-3000:]
    assert "shipped detector 'rgb'" in done.stdout and "photo.jpg: " in done.stdout, done.stdout
    written = json.loads((tmp_path / "predictions" / "predictions.json").read_text())
    assert written["meta"]["checkpoint"] == "pretrained:rgb" and "photo.jpg" in written["images"]
