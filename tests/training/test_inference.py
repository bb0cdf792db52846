"""GraspPointDetector and the predict CLI: the training-scale resize and the mapping back
to original pixels, input checks, predictions files and overlays."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from pipeline_helpers import compose_config, make_trainer, single_thread  # noqa: F401

from dataset_contract import approach_angle, read_predictions
from dataset_contract.io import atomic_save_image, atomic_save_npy
from training.data.shapes import write_shapes_dataset
from training.data.transforms import points_to_network, scale_points
from training.inference import GraspPointDetector, decode_outputs, to_original
from training.localization import build_localizer
from training.predict import run as predict_run
from training.targets import make_targets

pytestmark = pytest.mark.usefixtures("single_thread")


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("inference")
    root = write_shapes_dataset(tmp / "shapes", count=4, size=48)
    make_trainer(tmp / "run", root, size=64, max_steps=1).fit()
    return tmp / "run" / "last.pt"


@pytest.mark.parametrize("kind", ["voting", "locnet"])
def test_perfect_fields_decode_to_the_original_corners(kind):
    """Ground-truth fields at the network size (64x96) decode, after mapping back, to the
    labels of the 1080x1920 original: the resize and its inverse agree."""
    try:
        localizer = build_localizer(kind=kind)
    except FileNotFoundError as missing:
        pytest.skip(str(missing))
    original, network = (1080, 1920), (64, 96)
    labels = np.array([[400.0, 300.0, 380.0, 280.0], [1500.0, 700.0, 1530.0, 720.0], [900.0, 200.0, 900.0, 170.0]])
    corners = points_to_network(labels[:, :2], original, network)
    angles = approach_angle(scale_points(labels, original, network))
    targets = make_targets(torch.as_tensor(corners), torch.as_tensor(angles), *network)
    outputs = {"direction": targets["direction"][None], "orientation": targets["orientation"][None]}
    heatmap = localizer(outputs["direction"][:, :2])
    points, scores, read = decode_outputs(outputs, heatmap, threshold=0.2, peak_options={"border": 2})[0]
    detections = to_original(points, scores, read, network, original)
    assert len(detections) == 3
    order = [int(np.argmin(np.linalg.norm(detections.points - c, axis=1))) for c in labels[:, :2]]
    scale = np.array([1920 / 96, 1080 / 64])
    assert np.all(np.abs(detections.points[order] - labels[:, :2]) <= 1.5 * scale)
    difference = np.angle(np.exp(1j * (detections.angles[order] - approach_angle(labels))))
    assert np.all(np.abs(np.degrees(difference)) < 3)
    assert detections.image_size == (1920, 1080)


def test_detector_runs_at_the_training_scale(checkpoint):
    detector = GraspPointDetector.from_checkpoint(checkpoint, localizer="voting", threshold=0.0)
    assert detector.size == (64, 64) and detector.channels == "rgbd"
    rng = np.random.default_rng(0)
    rgb = rng.integers(0, 255, (90, 160, 3), dtype=np.uint8)
    depth = rng.uniform(500, 900, (90, 160)).astype(np.float32)
    assert tuple(detector.preprocess(rgb, depth).shape) == (1, 4, 64, 64)
    detections = detector.predict(rgb, depth)
    assert len(detections) > 0
    assert detections.points.shape == (len(detections), 2) and detections.angles.shape == (len(detections),)
    assert (detections.points[:, 0] <= 160).all() and (detections.points[:, 1] <= 90).all()
    with pytest.raises(ValueError, match="depth"):
        detector.predict(rgb)
    with pytest.raises(ValueError, match="uint8"):
        detector.predict(rgb.astype(np.float32), depth)
    with pytest.raises(ValueError, match="does not match"):
        detector.predict(rgb, depth[:10])


def test_checkpoint_carries_the_depth_encoding_to_the_detector(tmp_path):
    """A model trained on height above the table gets the same encoding at inference."""
    from dataset_contract.depth import encode_depth
    from training.data.transforms import resize_depth

    root = write_shapes_dataset(tmp_path / "shapes", count=4, size=48)
    make_trainer(tmp_path / "run", root, size=32, max_steps=1, depth_encoding="table_height").fit()
    detector = GraspPointDetector.from_checkpoint(tmp_path / "run" / "last.pt", localizer="voting")
    assert detector.depth_encoding == "table_height"
    rgb = np.zeros((48, 64, 3), dtype=np.uint8)
    depth = np.full((48, 64), 800.0, dtype=np.float32)
    depth[10:20, 10:30] -= 20.0  # 2 cm above the table
    expected = resize_depth(encode_depth(depth, "table_height"), (32, 32))
    assert torch.allclose(detector.preprocess(rgb, depth)[0, 3], torch.from_numpy(expected))
    assert float(detector.preprocess(rgb, depth)[0, 3].max()) > 0.6  # absolute depth would read 0.39


def test_predict_cli_on_a_dataset_and_on_a_plain_folder(tmp_path, checkpoint):
    dataset = write_shapes_dataset(tmp_path / "data", count=3, size=40)
    cfg = compose_config("predict", [f"checkpoint={checkpoint}", f"input={dataset}", f"out={tmp_path / 'out1'}",
                                     "localizer_kind=voting"])
    predictions = read_predictions(predict_run(cfg))
    assert len(predictions) == 3 and all(p.image_size == (40, 40) for p in predictions.values())
    assert len(list((tmp_path / "out1" / "overlays").glob("*.jpg"))) == 3

    folder = tmp_path / "photos"
    rng = np.random.default_rng(1)
    for name, (h, w) in {"a": (50, 70), "b": (33, 64)}.items():
        atomic_save_image(folder / "rgb" / f"{name}.png", rng.integers(0, 255, (h, w, 3), dtype=np.uint8))
        atomic_save_npy(folder / "depth" / f"{name}.npy", np.full((h, w), 800.0, np.float32))
    cfg = compose_config("predict", [f"checkpoint={checkpoint}", f"input={folder}", f"out={tmp_path / 'out2'}",
                                     "localizer_kind=voting", "overlays=false"])
    predictions = read_predictions(predict_run(cfg))
    assert sorted(predictions) == ["rgb/a.png", "rgb/b.png"]
    assert predictions["rgb/b.png"].image_size == (64, 33)


def test_missing_depth_for_an_rgbd_model_names_the_image(tmp_path, checkpoint):
    folder = tmp_path / "photos"
    atomic_save_image(folder / "x.png", np.zeros((20, 20, 3), np.uint8))
    cfg = compose_config("predict", [f"checkpoint={checkpoint}", f"input={folder}", f"out={tmp_path / 'out'}",
                                     "localizer_kind=voting"])
    with pytest.raises(ValueError, match="x.png: no depth file"):
        predict_run(cfg)
