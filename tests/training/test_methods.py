"""Methods as plug-ins: every Table IV baseline trains through the shared trainer (CLI
configs, tiny sizes), validates with the shared evaluator, resumes exactly, and exports a
predictions file that the evaluator scores; targets and decoders invert each other."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import torch
from fixtures.shapes import write_shapes_dataset
from hydra.utils import instantiate
from pipeline_helpers import compose_config, single_thread  # noqa: F401

from dataset_contract import open_dataset, read_predictions
from evaluation import evaluate_predictions
from training.data import TowelDataset
from training.inference import GraspPointDetector
from training.methods import CenterNetMethod, FasterRCNNMethod, HeatmapMethod, KeypointTargets
from training.methods.faster_rcnn import corner_boxes
from training.train import Trainer, run

pytestmark = pytest.mark.usefixtures("single_thread")

#: method -> (its tiny model config, data channels)
BASELINES = {"heatmap": ("heatmap_tiny", "rgbd"), "centernet": ("centernet_tiny", "rgbd"),
             "faster_rcnn": ("faster_rcnn_tiny", "rgb"), "detr": ("detr_tiny", "rgb"),
             "deformable_detr": ("deformable_detr_tiny", "rgb")}
#: the methods that need an optional dependency (the "detr" extra: transformers)
NEEDS_TRANSFORMERS = {"detr", "deformable_detr"}
try:
    import transformers  # noqa: F401

    HAS_TRANSFORMERS = True
except ImportError:
    HAS_TRANSFORMERS = False


def methods(names=None):
    """pytest params of the baselines, the transformers ones skipped where it is not installed."""
    return [pytest.param(m, marks=pytest.mark.skipif(m in NEEDS_TRANSFORMERS and not HAS_TRANSFORMERS,
                                                     reason="needs transformers (the detr extra)"))
            for m in sorted(names or BASELINES)]


@pytest.fixture
def shapes_root(tmp_path):
    return write_shapes_dataset(tmp_path / "shapes", count=8, size=48)


def tiny_overrides(method: str, root, run_dir, size: int = 32, epochs: int = 1, extra: tuple[str, ...] = ()):
    model, channels = BASELINES[method]
    return [f"method={method}", f"model={model}", f"synthetic_root={root}", f"run_dir={run_dir}", f"data.size={size}",
            f"trainer.epochs={epochs}", "trainer.num_workers=0", "trainer.eval_size=null", "trainer.progress=false",
            "trainer.image_log_every_steps=1", "trainer.log_every_steps=1", "trainer.checkpoint_every_steps=0",
            "trainer.batch_size=4", "trainer.device=cpu",
            f"+data.val={{_target_:training.data.TowelDataset,root:'{root}',size:{size},channels:{channels}}}", *extra]


@pytest.mark.parametrize("method", methods())
def test_baseline_trains_validates_logs_and_exports_predictions(tmp_path, shapes_root, method):
    # 64 px: at batch 1 (the detector) a 32 px input leaves 1x1 stride-32 maps, too small for GroupNorm
    metrics = run(compose_config("train", tiny_overrides(method, shapes_root, tmp_path / "run", size=64)))
    assert 0.0 <= metrics["val/f1@20px"] <= 1.0
    state = torch.load(tmp_path / "run" / "last.pt", weights_only=True)
    assert state["finished"] and state["step"] == 2 and state["method"] == method
    assert list((tmp_path / "run" / "tensorboard").glob("events.*"))

    from training.predict import run as predict_run

    out = tmp_path / "predict"
    path = predict_run(compose_config("predict", [f"checkpoint={tmp_path / 'run' / 'last.pt'}",
                                                  f"input={shapes_root}", f"out={out}", "threshold=0.0",
                                                  "max_overlays=2"]))
    predictions = read_predictions(path)
    samples = open_dataset(shapes_root)
    assert set(predictions) == {s.key for s in samples}
    results = evaluate_predictions(samples, predictions, eval_size=None)
    assert 0.0 <= results["metrics"]["f1@20px"] <= 1.0
    assert len(list((out / "overlays").glob("*.jpg"))) == 2
    assert json.loads(path.read_text())["meta"]["threshold"] == 0.0


@pytest.mark.parametrize("method", methods())
def test_baseline_resumes_exactly(tmp_path, method):
    root = write_shapes_dataset(tmp_path / "shapes", count=12, size=40)  # 3 steps per epoch

    def fit(run_dir, max_steps):
        cfg = compose_config("train", tiny_overrides(method, root, run_dir, epochs=3, extra=(
            f"trainer.max_steps={max_steps}", "trainer.tensorboard=false", "~data.val")))
        run(cfg)
        return torch.load(run_dir / "last.pt", weights_only=True)

    straight = fit(tmp_path / "straight", 4)
    fit(tmp_path / "resumed", 2)
    resumed = fit(tmp_path / "resumed", 4)
    assert straight["step"] == resumed["step"] == 4 and straight["epoch"] == resumed["epoch"] == 1
    for key, value in straight["model"].items():
        assert torch.equal(value, resumed["model"][key]), key
    assert torch.equal(straight["rng"]["torch"], resumed["rng"]["torch"])


def test_cedirnet_is_the_default_method():
    cfg = compose_config("train", [])
    assert cfg.method._target_ == "training.methods.CeDiRNetMethod"
    assert cfg.loss._target_ == "training.losses.CeDiRNetLoss" and cfg.model._target_.endswith("build_dense_regnet")
    assert cfg.evaluator._target_ == "evaluation.evaluate_predictions"


@pytest.mark.parametrize("method", methods())
def test_paper_scale_configs_name_the_paper_backbones(method):
    model = {"heatmap": "heatmap_convnext_base", "centernet": "centernet_convnext_base",
             "faster_rcnn": "faster_rcnn_resnext101", "detr": "detr_resnet50",
             "deformable_detr": "deformable_detr_resnet50"}[method]
    cfg = compose_config("train", [f"method={method}", f"model={model}"])
    assert cfg.model.pretrained is True and cfg.model.in_channels == 3
    assert cfg.model.get("encoder", cfg.model.get("backbone")) in ("convnext_base", "resnext101_32x8d", "resnet50")
    cpu = compose_config("train", [f"method={method}"])
    assert cpu.model.pretrained == "offline"


def test_heatmap_targets_peak_at_the_corners_and_decode_back():
    corners = torch.tensor([[10.0, 12.0], [30.0, 5.0]])
    angles = torch.tensor([0.5, -2.0])
    targets = KeypointTargets(stride=1, sigma=2.0, angle_radius=3.0)(corners, angles, (48, 40))
    assert targets["heatmap"].shape == (1, 40, 48) and targets["heatmap"].max() == pytest.approx(1.0)
    assert targets["heatmap"][0, 12, 10] == pytest.approx(1.0) and targets["heatmap"][0, 5, 30] == pytest.approx(1.0)
    assert targets["angle_mask"][0, 12, 10] == 1 and targets["angle_mask"][0, 30, 40] == 0

    method = HeatmapMethod(sigma=2.0, peak_options={"border": 2})

    def model(image):  # a perfect network: logits of the true heatmap, the true angles
        heatmap = targets["heatmap"][None].clamp(1e-6, 1 - 1e-6)
        return {"heatmap": torch.log(heatmap / (1 - heatmap)), "angle": targets["angle"][None]}

    points, scores, decoded_angles = method.detect(model, torch.zeros(1, 3, 40, 48), 0.5)[0]
    order = np.argsort(points[:, 0])
    np.testing.assert_allclose(points[order], corners.numpy())
    np.testing.assert_allclose(decoded_angles[order], angles.numpy(), atol=1e-5)


def test_centernet_offsets_recover_sub_pixel_corners():
    corners = torch.tensor([[10.3, 12.9], [30.0, 5.5]])
    angles = torch.tensor([1.0, 3.0])
    method = CenterNetMethod()
    targets = method.target_builder()(corners, angles, (48, 40))
    assert targets["heatmap"].shape == (1, 10, 12) and int(targets["center_mask"].sum()) == 2
    assert targets["heatmap"].eq(1.0).sum() == 2  # exactly one positive cell per corner (focal loss)

    def model(image):
        heatmap = targets["heatmap"][None].clamp(1e-6, 1 - 1e-6)
        return {"heatmap": torch.log(heatmap / (1 - heatmap)), "offset": targets["offset"][None],
                "angle": targets["angle"][None]}

    points, _, decoded_angles = method.detect(model, torch.zeros(1, 3, 40, 48), 0.5)[0]
    order = np.argsort(points[:, 0])
    np.testing.assert_allclose(points[order], corners.numpy(), atol=1e-5)
    np.testing.assert_allclose(decoded_angles[order], angles.numpy(), atol=1e-5)


def test_focal_loss_is_small_for_the_target_and_large_for_its_opposite():
    from training.methods.keypoints import focal_loss

    target = KeypointTargets(stride=4, sigma=1.0, centre_on_cell=True)(torch.tensor([[16.0, 16.0]]),
                                                                        torch.zeros(1), (32, 32))["heatmap"][None]
    good = torch.logit(target.clamp(1e-4, 1 - 1e-4))
    shifted = torch.roll(good, shifts=2, dims=-1)  # the right blob, two cells off
    assert focal_loss(good, target) < focal_loss(shifted, target) < focal_loss(-good, target)
    assert focal_loss(good, target) < 0.1 * focal_loss(-good, target)


@pytest.mark.parametrize("heatmap_loss", ["weighted_bce", "focal"])
def test_keypoint_losses_prefer_the_true_heatmap_with_either_heatmap_term(heatmap_loss):
    """Both heatmap terms work in both methods' losses, so the two methods' gap can be split
    into the loss's share and the output stride's (docs/baselines.md)."""
    from training.methods import CenterNetLoss, HeatmapLoss

    corners, angles = torch.tensor([[10.3, 12.9], [30.0, 5.5]]), torch.tensor([1.0, 3.0])
    full = HeatmapMethod(centre_on_pixel=True).target_builder()(corners, angles, (48, 40))
    assert full["heatmap"].eq(1.0).sum() == 2 and full["heatmap"][0, 12, 10] == 1.0  # positives at the floor pixels
    stride4 = CenterNetMethod().target_builder()(corners, angles, (48, 40))
    for loss, targets in ((HeatmapLoss(heatmap_loss=heatmap_loss), full),
                          (CenterNetLoss(heatmap_loss=heatmap_loss), stride4)):
        batch = {k: v[None] for k, v in targets.items()}
        good = torch.logit(batch["heatmap"].clamp(1e-4, 1 - 1e-4))
        outputs = {"heatmap": good, "angle": batch["angle"], "offset": batch.get("offset", torch.zeros(1, 2, 1, 1))}
        shifted = dict(outputs, heatmap=torch.roll(good, shifts=3, dims=-1))
        assert loss(outputs, batch)[1]["loss_heatmap"] < loss(shifted, batch)[1]["loss_heatmap"]


def test_an_unknown_heatmap_term_is_refused_by_its_config_key():
    from training.methods import HeatmapLoss

    with pytest.raises(ValueError, match="loss.heatmap_loss"):
        HeatmapLoss(heatmap_loss="dice")


def test_corner_boxes_are_centred_and_padded():
    boxes = corner_boxes(torch.tensor([[0.0, 5.0]]), 12, shift=7)
    assert boxes.tolist() == [[1.0, 6.0, 13.0, 18.0]]
    assert FasterRCNNMethod(box_size=12).pad == 7


def test_faster_rcnn_detections_are_box_centres(tmp_path):
    method = FasterRCNNMethod(box_size=12)

    def model(images):  # a detector that finds one box centred on (20, 9) of the UNPADDED image
        assert images[0].shape[-2:] == (30 + 2 * method.pad, 40 + 2 * method.pad)
        box = corner_boxes(torch.tensor([[20.0, 9.0]]), 12, method.pad)
        return [{"boxes": box, "scores": torch.tensor([0.9]), "labels": torch.tensor([1])} for _ in images]

    points, scores, angles = method.detect(model, torch.zeros(2, 3, 30, 40), 0.5)[1]
    np.testing.assert_allclose(points, [[20.0, 9.0]])
    assert angles is None and scores.tolist() == [pytest.approx(0.9)]


def test_faster_rcnn_refuses_rgbd_with_a_clear_error():
    from training.models import ModelConfigError, build_faster_rcnn

    with pytest.raises(ModelConfigError, match="RGB only"):
        build_faster_rcnn(backbone="tiny", in_channels=4)


def test_a_baseline_checkpoint_predicts_through_the_detector(tmp_path, shapes_root):
    run(compose_config("train", tiny_overrides("heatmap", shapes_root, tmp_path / "run", size=64,
                                               extra=("~data.val",))))
    detector = GraspPointDetector.from_checkpoint(tmp_path / "run" / "last.pt", threshold=0.0)
    assert isinstance(detector.method, HeatmapMethod) and detector.localizer is None
    sample = open_dataset(shapes_root)[0]
    from dataset_contract import load_depth_mm, load_rgb

    detections = detector.predict(load_rgb(sample.rgb_path), load_depth_mm(sample.depth_path))
    assert detections.image_size == (48, 48) and detections.angles is not None
    assert all(math.isfinite(v) for v in detections.points.ravel())


def test_trainer_without_an_evaluator_does_not_validate(tmp_path, shapes_root):
    cfg = compose_config("train", tiny_overrides("centernet", shapes_root, tmp_path / "run"))
    trainer = Trainer(model=instantiate(cfg.model), loss=instantiate(cfg.loss), model_config=dict(cfg.model),
                      train_set=instantiate(cfg.data.train), val_set=TowelDataset(shapes_root, size=32),
                      make_optimizer=lambda params: torch.optim.Adam(params, lr=1e-3),
                      make_scheduler=lambda optimizer, total_iters: torch.optim.lr_scheduler.PolynomialLR(
                          optimizer, total_iters=total_iters), run_dir=tmp_path / "run",
                      method=instantiate(cfg.method), device="cpu", max_steps=1, progress=False, tensorboard=False)
    assert trainer.train_set.targets is trainer.method.targets  # the method's targets reach the data
    assert trainer.fit() == {}
