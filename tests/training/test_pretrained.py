"""Shipped detectors: the registry, SHA-256 checks, the release cut and predict's default."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch
from fixtures.shapes import write_shapes_dataset
from pipeline_helpers import make_trainer, single_thread  # noqa: F401

from pipeline.release_detector import release_state
from training.checkpoint import load_checkpoint, save_checkpoint
from training.inference import GraspPointDetector
from training.predict import InputImage, pretrained_name
from training.pretrained import REGISTRY_FORMAT, PretrainedError, pretrained_checkpoint, read_registry, sha256_of

pytestmark = pytest.mark.usefixtures("single_thread")


@pytest.fixture(scope="module")
def run_checkpoint(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("pretrained")
    root = write_shapes_dataset(tmp / "shapes", count=4, size=48)
    make_trainer(tmp / "run", root, size=64, max_steps=1).fit()
    return tmp / "run" / "last.pt"


def _ship(folder, run_checkpoint, threshold=0.37):
    state = release_state(load_checkpoint(run_checkpoint), threshold, {"name": "rgbd", "version": 1})
    save_checkpoint(folder / "detector_rgbd_v1.pt", state)
    (folder / "detector_rgbd_v1.onnx").write_bytes(b"not used here")
    entry = {"checkpoint": "detector_rgbd_v1.pt", "sha256": sha256_of(folder / "detector_rgbd_v1.pt"),
             "onnx": "detector_rgbd_v1.onnx", "onnx_sha256": sha256_of(folder / "detector_rgbd_v1.onnx")}
    (folder / "detectors.json").write_text(json.dumps({"format": REGISTRY_FORMAT, "detectors": {"rgbd": entry}}))
    return folder / "detector_rgbd_v1.pt"


def test_a_release_keeps_the_weights_and_the_threshold_and_drops_the_training_state(tmp_path, run_checkpoint):
    shipped = _ship(tmp_path, run_checkpoint)
    state = torch.load(shipped, weights_only=True)
    assert not {"optimizer", "scheduler", "rng", "loss"} & set(state)
    assert state["config"]["trainer"]["peak_threshold"] == pytest.approx(0.37)
    assert shipped.stat().st_size < run_checkpoint.stat().st_size
    detector = GraspPointDetector.from_checkpoint(shipped, localizer="voting")
    assert detector.threshold == pytest.approx(0.37)
    original = GraspPointDetector.from_checkpoint(run_checkpoint, localizer="voting")
    rgb, depth = np.full((48, 64, 3), 128, np.uint8), np.full((48, 64), 800.0, np.float32)
    image = detector.preprocess(rgb, depth)
    out_a, heat_a = detector.forward(image)
    out_b, heat_b = original.forward(image)
    torch.testing.assert_close(heat_a, heat_b)   # the same weights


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
