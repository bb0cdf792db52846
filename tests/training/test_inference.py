"""GraspPointDetector and the predict CLI: the training-scale resize and the mapping back
to original pixels, input checks, predictions files and overlays."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from fixtures.shapes import write_shapes_dataset
from pipeline_helpers import compose_config, make_trainer, one_step_checkpoint, single_thread  # noqa: F401

from dataset_contract import approach_angle, read_predictions
from dataset_contract.io import atomic_save_image, atomic_save_npy
from training.data.transforms import points_to_network, scale_points
from training.inference import GraspPointDetector, decode_outputs, to_original
from training.localization import build_localizer
from training.predict import run as predict_run
from training.targets import make_targets

pytestmark = pytest.mark.usefixtures("single_thread")


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    return one_step_checkpoint(tmp_path_factory.mktemp("inference"))


@pytest.mark.parametrize("kind", ["voting", "locnet", "locnet_lite"])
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
    targets = make_targets(torch.as_tensor(corners), torch.as_tensor(angles), (network[1], network[0]))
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


# -- aspect-preserving inference (data.resize=short_side) ------------------------------------


class MarkerModel(torch.nn.Module):
    """A stand-in for DenseRegNet: the perfect fields of one corner at the reddest input
    pixel, with approach angle ``angle`` (radians, network pixels). It insists on inputs
    padded to the network stride, as the detector must deliver them."""

    in_channels = 3

    def __init__(self, angle: float) -> None:
        super().__init__()
        self.angle = angle

    def forward(self, image: torch.Tensor) -> dict[str, torch.Tensor]:
        assert image.shape[-2] % 32 == 0 and image.shape[-1] % 32 == 0, tuple(image.shape)
        height, width = image.shape[-2:]
        fields = {"direction": [], "orientation": []}
        for one in image:
            redness = one[0] - one[1]
            y, x = divmod(int(torch.argmax(redness)), width)
            targets = make_targets(torch.tensor([[float(x), float(y)]]), torch.tensor([self.angle]), (width, height))
            fields["direction"].append(targets["direction"])
            fields["orientation"].append(targets["orientation"])
        return {k: torch.stack(v) for k, v in fields.items()}


@pytest.mark.parametrize("resize", ["short_side", "stretch"])
def test_detector_on_a_16_9_frame_returns_original_pixels(resize):
    """A red marker at (500, 100) of a 640x360 frame: the detector runs the whole frame at
    114x64 (short_side; padded to 128x64 for the network) or squashed to 64x64 (stretch)
    and reports the marker in the frame's own pixels, within one network pixel, with the
    angle mapped back through the same resize."""
    from dataset_contract.angles import scale_angles

    rgb = np.full((360, 640, 3), 30, np.uint8)
    rgb[97:104, 497:504] = (255, 0, 0)
    detector = GraspPointDetector(MarkerModel(angle=0.6), build_localizer(kind="voting"), size=64, channels="rgb",
                                  threshold=0.3, peak_options={"border": 2}, resize=resize)
    network = (64, 114) if resize == "short_side" else (64, 64)
    assert tuple(detector.preprocess(rgb, None).shape) == (1, 3, *network)
    detections = detector.predict(rgb)
    assert len(detections) == 1 and detections.image_size == (640, 360)
    pixel = np.array([640 / network[1], 360 / network[0]])
    assert np.all(np.abs(detections.points[0] - [500, 100]) <= pixel)
    expected_angle = scale_angles(np.array([0.6]), 640 / network[1], 360 / network[0])
    np.testing.assert_allclose(detections.angles, expected_angle, atol=1e-9)
    if resize == "short_side":
        assert abs(detections.angles[0] - 0.6) < 0.01  # the aspect was kept: the angle is the camera's


def _mixed_aspect_shapes(root, shapes=((48, 48), (54, 96), (48, 64), (64, 64))):
    """Quadrilateral 'towels' (fixtures.shapes labels) on frames of several aspects."""
    from fixtures.shapes import quadrilateral_labels

    from dataset_contract.writer import rebuild_index, write_sample

    rng = np.random.default_rng(3)
    for i, (h, w) in enumerate(shapes):
        corners = np.array([[0.3 * w, 0.3 * h], [0.7 * w, 0.25 * h], [0.75 * w, 0.7 * h], [0.25 * w, 0.75 * h]])
        write_sample(root, f"{i:05d}", rng.integers(0, 90, (h, w, 3), dtype=np.uint8), quadrilateral_labels(corners),
                     depth_mm=np.full((h, w), 800.0, np.float32), rgb_suffix=".png")
    rebuild_index(root, {"name": "mixed"})
    return root


def test_short_side_training_validates_whole_frames_and_the_detector_follows(tmp_path):
    """Train on crops, validate on whole frames of mixed aspect; the checkpoint carries the
    mode, and its detector runs a 16:9 frame whole and answers in that frame's pixels."""
    from training.checkpoint import load_checkpoint

    root = _mixed_aspect_shapes(tmp_path / "mixed")
    trainer = make_trainer(tmp_path / "run", root, size=32, epochs=1, batch_size=2, val_root=root,
                           resize="short_side")
    metrics = trainer.fit()
    assert "val/f1@20px" in metrics
    assert load_checkpoint(tmp_path / "run" / "last.pt")["data"]["resize"] == "short_side"
    detector = GraspPointDetector.from_checkpoint(tmp_path / "run" / "last.pt", localizer="voting", threshold=0.0)
    assert detector.resize == "short_side" and detector.size == (32, 32)
    rgb = np.random.default_rng(0).integers(0, 255, (90, 160, 3), dtype=np.uint8)
    depth = np.full((90, 160), 800.0, np.float32)
    assert tuple(detector.preprocess(rgb, depth).shape) == (1, 4, 32, 57)
    detections = detector.predict(rgb, depth)
    assert len(detections) > 0 and detections.image_size == (160, 90)
    assert (detections.points >= -0.5).all() and (detections.points[:, 0] < 160).all()
    assert (detections.points[:, 1] < 90).all()


def test_padding_matches_the_network_stride():
    from training.data.transforms import NETWORK_STRIDE, pad_to_multiple, unpad
    from training.models.dense_regnet import INPUT_MULTIPLE

    assert NETWORK_STRIDE == INPUT_MULTIPLE
    image = torch.rand(1, 4, 57, 100)
    padded = pad_to_multiple(image)
    assert tuple(padded.shape) == (1, 4, 64, 128)
    assert torch.equal(unpad(padded, (57, 100)), image) and torch.equal(padded[..., 63, 127], image[..., 56, 99])


def test_predict_cli_refuses_missing_inputs_in_one_line(tmp_path):
    import subprocess
    import sys

    for args, named in (([], "'input'"), (["checkpoint=pretrained:rgbx", f"input={tmp_path}"], "shipped detectors are"),
                        ([f"checkpoint={tmp_path / 'none.pt'}", f"input={tmp_path}", f"out={tmp_path / 'o'}"],
                         "is not a file")):
        done = subprocess.run([sys.executable, "-m", "training.predict", *args], cwd=tmp_path, capture_output=True,
                              text=True, timeout=120, env={**__import__("os").environ, "HF_HUB_OFFLINE": "1"})
        assert done.returncode == 2, done.stderr
        lines = [line for line in done.stderr.splitlines() if line.strip()]
        assert len(lines) == 1 and named in lines[0], done.stderr
    assert list(tmp_path.iterdir()) == []


def test_a_single_image_file_is_an_input(tmp_path):
    from PIL import Image

    from training.predict import list_inputs

    photo = tmp_path / "photo.jpg"
    Image.fromarray(np.zeros((8, 8, 3), np.uint8)).save(photo)
    (items,) = list_inputs(photo)
    assert items.key == "photo.jpg" and items.rgb_path == photo and items.depth_path is None
    np.save(tmp_path / "photo.npy", np.ones((8, 8), np.float32))
    assert list_inputs(photo)[0].depth_path == tmp_path / "photo.npy"


# -- the size convention: sizes are (width, height), array shapes (height, width) -----------


def test_to_original_on_a_non_square_frame():
    """A 100x50 network frame (shape (50, 100)) of an 800x200 image (shape (200, 800)):
    x scales by 8, y by 4, pixel centres to pixel centres; image_size is (width, height)."""
    detections = to_original(np.array([[9.5, 4.5], [0.0, 49.0]]), np.array([0.9, 0.5]), np.array([0.0, np.pi / 2]),
                             (50, 100), (200, 800))
    np.testing.assert_allclose(detections.points, [[79.5, 19.5], [3.5, 197.5]])
    assert detections.image_size == (800, 200)
    np.testing.assert_allclose(detections.angles, [0.0, np.pi / 2], atol=1e-12)  # axis-aligned: unturned
    shifted = to_original(np.array([[9.5, 4.5]]), np.array([0.9]), None, (50, 100), (200, 800), offset=(10, 5))
    np.testing.assert_allclose(shifted.points, [[159.5, 39.5]])


def test_a_non_square_stretch_size_is_width_by_height():
    """size=(96, 48) is 96 wide and 48 high: a 640x360 frame is fed as (1, 3, 48, 96) and the
    marker at (500, 100) comes back in the frame's pixels."""
    rgb = np.full((360, 640, 3), 30, np.uint8)
    rgb[97:104, 497:504] = (255, 0, 0)
    detector = GraspPointDetector(MarkerModel(angle=0.6), build_localizer(kind="voting"), size=(96, 48),
                                  channels="rgb", threshold=0.3, peak_options={"border": 2})
    assert detector.size == (96, 48) and detector.network_shape((360, 640)) == (48, 96)
    assert tuple(detector.preprocess(rgb, None).shape) == (1, 3, 48, 96)
    detections = detector.predict(rgb)
    assert len(detections) == 1 and detections.image_size == (640, 360)
    assert np.all(np.abs(detections.points[0] - [500, 100]) <= [640 / 96, 360 / 48])


def test_checkpoints_store_the_size_as_width_height_and_old_ones_load_as_before(tmp_path, checkpoint):
    """New checkpoints: data.size = [width, height] with size_order; a checkpoint from before
    the convention (data.size = [height, width], no size_order) loads to the same detector."""
    from training.checkpoint import SIZE_ORDER, CheckpointError, checkpoint_input_size

    state = torch.load(checkpoint, weights_only=True)
    assert state["data"]["size"] == [64, 64] and state["data"]["size_order"] == SIZE_ORDER
    old, new = dict(state), dict(state)
    old["data"] = {k: v for k, v in state["data"].items() if k != "size_order"} | {"size": [48, 96]}  # (h, w)
    new["data"] = dict(state["data"]) | {"size": [96, 48]}  # (w, h)
    shapes = []
    for name, form in (("old.pt", old), ("new.pt", new)):
        torch.save(form, tmp_path / name)
        detector = GraspPointDetector.from_checkpoint(tmp_path / name, localizer="voting")
        assert detector.size == (96, 48)
        shapes.append(tuple(detector.preprocess(np.zeros((90, 160, 3), np.uint8),
                                                np.full((90, 160), 800.0, np.float32)).shape))
    assert shapes == [(1, 4, 48, 96)] * 2
    assert checkpoint_input_size({"size": 256}) == 256
    with pytest.raises(CheckpointError, match="size_order"):
        checkpoint_input_size({"size": [96, 48], "size_order": "height_width"})


def test_a_localizer_kind_replaces_the_runs_localizer_and_keeps_its_distance_gate(tmp_path, checkpoint):
    """The demo's runs gate LocNet with DenseRegNet's distance channel: asking for another
    kind (the lite LocNet, voting) swaps what makes the heatmap, not the gate."""
    from training.localization import DistanceGate, LocNet, VotingLocalizer

    state = torch.load(checkpoint, weights_only=True)
    state["config"]["localizer"] = {"_target_": "training.localization.build_localizer", "kind": "locnet",
                                    "checkpoint": None, "distance_gate": 8.0, "gate_free_px": 2.0, "gate_window": 9}
    gated = tmp_path / "gated.pt"
    torch.save(state, gated)
    inner = {}
    for kind in (None, "locnet_lite", "voting"):
        localizer = GraspPointDetector.from_checkpoint(gated, localizer=kind).localizer
        assert isinstance(localizer, DistanceGate) and localizer.strength == 8.0
        inner[kind] = localizer.localizer
    assert isinstance(inner[None], LocNet) and inner[None].output_stride == 1
    assert isinstance(inner["locnet_lite"], LocNet) and inner["locnet_lite"].output_stride == 2
    assert isinstance(inner["voting"], VotingLocalizer)
    plain = VotingLocalizer()
    assert isinstance(GraspPointDetector.from_checkpoint(gated, localizer=plain).localizer, VotingLocalizer)
