"""``python -m training.predict input=... [checkpoint=...] [out=...]``: run a detector over
one image, a folder of images of any size or a dataset; write a predictions file (the
evaluation package's format, dataset_contract.predictions) and overlay images.

``checkpoint=pretrained`` (the default) takes a shipped detector (training.pretrained):
the RGB-D one when every input image has a depth file, else the RGB one;
``pretrained:rgb`` / ``pretrained:rgbd`` pick one, and a file path runs your own.

``intrinsics=realsense`` (a conf/camera preset), ``intrinsics=camera.json`` (fx, fy, cx,
cy) or ``intrinsics=meta`` (each sample's simgen meta file) adds the 3-D grasps
(training.grasps3d, docs/grasps3d.md) from each image's depth.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import hydra
import numpy as np
from omegaconf import DictConfig
from tqdm import tqdm

from dataset_contract import DatasetError, ImagePrediction, load_depth_mm, load_rgb, open_dataset, write_predictions
from dataset_contract.cli import InputError, check_choice, check_given, reports, run_app
from dataset_contract.reader import ANNOTATIONS_FILE, annotation_files
from dataset_contract.resources import config_path
from training.checkpoint import CheckpointError
from training.inference import GraspPointDetector
from training.models.flip_average import FLIP_SETS
from training.pretrained import PretrainedError

IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png")
PREDICTIONS_FILE = "predictions.json"


@dataclass(frozen=True)
class InputImage:
    key: str  # path relative to the input folder (the dataset key for datasets)
    rgb_path: Path
    depth_path: Path | None
    points: np.ndarray | None  # (N, 4) labels when the input is an annotated dataset
    meta_path: Path | None = None  # simgen meta file (camera intrinsics), when there is one


def list_inputs(folder: str | Path, split: str | None = None) -> list[InputImage]:
    """The images to run on: a canonical dataset's samples (optionally one split), every
    .jpg/.png under a plain folder (skipping depth/ and mask/ folders), or one image file
    (its depth, when there is one, from <stem>.npy beside it)."""
    folder = Path(folder)
    if folder.is_file():
        if folder.suffix.lower() not in IMAGE_SUFFIXES:
            raise DatasetError(folder, f"not an image ({', '.join(IMAGE_SUFFIXES)})")
        if split:
            raise DatasetError(folder, "split= needs an annotated dataset folder, not one image")
        depth = folder.with_suffix(".npy")
        return [InputImage(folder.name, folder, depth if depth.is_file() else None, None)]
    if not folder.is_dir():
        raise DatasetError(folder, "input not found (an image file, a folder of images or a dataset)")
    if annotation_files(folder):
        from dataset_contract import filter_samples
        from dataset_contract.split_config import load_split

        samples = filter_samples(open_dataset(folder), load_split(split) if split else None)
        return [InputImage(s.key, s.rgb_path, s.depth_path, s.points, s.meta_path if s.meta_path.is_file() else None)
                for s in samples]
    if split:
        raise DatasetError(folder / ANNOTATIONS_FILE, "split= needs an annotated dataset (annotations.json)")
    images = []
    for path in sorted(folder.rglob("*")):
        if path.suffix.lower() not in IMAGE_SUFFIXES or {"depth", "mask", "instance"} & set(path.parts):
            continue
        candidates = [path.parent.parent / "depth" / f"{path.stem}.npy", path.with_suffix(".npy")]
        depth = next((c for c in candidates if c.is_file()), None)
        meta = path.parent.parent / "meta" / f"{path.stem}.json"
        images.append(InputImage(path.relative_to(folder).as_posix(), path, depth, None,
                                 meta if meta.is_file() else None))
    if not images:
        raise DatasetError(folder, f"no images ({', '.join(IMAGE_SUFFIXES)}) found")
    return images


def image_intrinsics(item: InputImage, intrinsics: str | None) -> object | None:
    """What ``intrinsics=`` means for one image: None, the image's simgen meta file
    ("meta"), or the preset name / file as given (training.grasps3d.load_intrinsics)."""
    if intrinsics is None:
        return None
    if str(intrinsics) == "meta":
        if item.meta_path is None:
            raise DatasetError(item.rgb_path, "intrinsics=meta but this image has no meta/<stem>.json "
                                              "(a simgen sample's); pass a camera preset or a JSON file instead")
        return item.meta_path
    return str(intrinsics)


def predict_images(detector: GraspPointDetector, images: list[InputImage], overlay_dir: Path | None = None,
                   max_overlays: int = 64, intrinsics: str | None = None) -> dict[str, ImagePrediction]:
    """Predictions keyed by image key; overlays of the first ``max_overlays`` images.
    ``intrinsics`` (see :func:`image_intrinsics`) adds 3-D grasps from each image's depth."""
    predictions: dict[str, ImagePrediction] = {}
    for i, item in enumerate(tqdm(images, desc="predict", unit="img")):
        rgb = load_rgb(item.rgb_path)
        depth = None
        camera = image_intrinsics(item, intrinsics)
        if detector.channels == "rgbd" or camera is not None:
            if item.depth_path is None:
                why = "the model is RGB-D" if detector.channels == "rgbd" else "intrinsics= asks for 3-D grasps"
                raise DatasetError(item.rgb_path, f"no depth file found for this image, and {why} "
                                                  "(expected depth/<stem>.npy beside rgb/, or <stem>.npy)")
            depth = load_depth_mm(item.depth_path)
        try:
            detections = detector.predict(rgb, depth, intrinsics=camera)
        except ValueError as exc:
            if camera is None:
                raise
            raise DatasetError(item.rgb_path, str(exc)) from None
        predictions[item.key] = detections.to_prediction()
        if overlay_dir is not None and i < max_overlays:
            from dataset_contract.io import atomic_save_image
            from dataset_contract.overlays import draw_overlay

            labels = item.points if item.points is not None else np.zeros((0, 4))
            name = item.key.replace("/", "__").rsplit(".", 1)[0] + ".jpg"
            atomic_save_image(overlay_dir / name, draw_overlay(rgb, labels, predictions[item.key]), quality=90)
    return predictions


PRETRAINED = "pretrained"


def pretrained_name(checkpoint: str, images: list[InputImage] | None) -> str | None:
    """The shipped detector ``checkpoint`` asks for (None: it is a file). Plain "pretrained"
    picks the RGB-D detector when every image has depth (and ``images`` is known), else RGB."""
    text = str(checkpoint)
    if text != PRETRAINED and not text.startswith(PRETRAINED + ":"):
        return None
    if ":" in text:
        return text.split(":", 1)[1]
    return "rgbd" if images and all(item.depth_path is not None for item in images) else "rgb"


def load_detector(cfg: DictConfig, images: list[InputImage]) -> GraspPointDetector:
    name = pretrained_name(cfg.checkpoint, images)
    if name is not None:
        return GraspPointDetector.from_pretrained(name, device=cfg.device, backend=cfg.backend,
                                                  threshold=cfg.threshold, localizer=cfg.localizer_kind,
                                                  test_time_flips=cfg.test_time_flips)
    return GraspPointDetector.from_checkpoint(cfg.checkpoint, device=cfg.device, localizer=cfg.localizer_kind,
                                              threshold=cfg.threshold, backend=cfg.backend, onnx_path=cfg.onnx_path,
                                              test_time_flips=cfg.test_time_flips)


def run(cfg: DictConfig) -> Path:
    images = list_inputs(cfg.input, cfg.split)
    detector = load_detector(cfg, images)
    name = pretrained_name(cfg.checkpoint, images)
    if name is not None:
        print(f"[predict] shipped detector {name!r} (checkpoint=pretrained:{name}; docs/model_card.md)")
    out = Path(cfg.out)
    intrinsics = cfg.get("intrinsics")
    predictions = predict_images(detector, images, out / "overlays" if cfg.overlays else None, int(cfg.max_overlays),
                                 intrinsics=intrinsics)
    path = out / PREDICTIONS_FILE
    source = f"{PRETRAINED}:{name}" if name is not None else str(cfg.checkpoint)
    write_predictions(path, predictions, meta={"checkpoint": source, "input": str(cfg.input),
                                               "split": cfg.split, "threshold": detector.threshold,
                                               "test_time_flips": detector.test_time_flips,
                                               "backend": cfg.backend, "intrinsics": intrinsics})
    for line in detection_lines(predictions, PRINTED_IMAGES):
        print(line)
    print(f"[predict] {len(predictions)} images -> {path}")
    return path


#: Images whose detections are printed (the file holds them all).
PRINTED_IMAGES = 10


def detection_lines(predictions: dict[str, ImagePrediction], limit: int) -> list[str]:
    """One line per detection of the first ``limit`` images: pixel position, score and the
    approach angle in degrees (ViCoS convention: the gripper's direction towards the corner)."""
    lines = []
    for key in list(predictions)[:limit]:
        p = predictions[key]
        lines.append(f"{key}: {len(p.scores)} detection(s)")
        angles = p.angles if p.angles is not None else [None] * len(p.scores)
        for (x, y), score, angle in zip(np.asarray(p.points).reshape(-1, 2), p.scores, angles):
            approach = "" if angle is None else f"  approach {np.degrees(angle):6.1f} deg"
            lines.append(f"  x {x:7.1f}  y {y:7.1f}  score {score:.2f}{approach}")
    if len(predictions) > limit:
        lines.append(f"... and {len(predictions) - limit} more images (all in the predictions file)")
    return lines


USAGE = "python -m training.predict input=IMAGE_OR_FOLDER [checkpoint=pretrained|pretrained:rgb|FILE] [out=DIR]"


def check_inputs(cfg: DictConfig) -> None:
    """Raise InputError naming what is missing or points nowhere, before anything is read or written."""
    check_given(cfg, ("checkpoint", "input", "out"), USAGE)
    name = pretrained_name(cfg.checkpoint, None)
    if name is not None:
        from training.pretrained import NAMES, PretrainedError, entry

        if name not in NAMES:
            raise InputError(f"checkpoint={cfg.checkpoint}: the shipped detectors are "
                             f"{', '.join(f'{PRETRAINED}:{n}' for n in NAMES)}")
        try:
            entry(name if ":" in str(cfg.checkpoint) else "rgb")
        except PretrainedError as err:
            raise InputError(f"checkpoint={cfg.checkpoint}: {err}") from None
    elif not Path(cfg.checkpoint).is_file():
        raise InputError(f"checkpoint={cfg.checkpoint} is not a file")
    if not Path(cfg.input).exists():
        raise InputError(f"input={cfg.input} not found (an image file, a folder of images or a dataset)")
    if Path(cfg.out).is_file():
        raise InputError(f"out={cfg.out} is a file, not a folder")
    if cfg.test_time_flips is not None:
        check_choice("test_time_flips", cfg.test_time_flips, FLIP_SETS)
    intrinsics = cfg.get("intrinsics")
    if intrinsics is not None and str(intrinsics) != "meta":
        from training.grasps3d import load_intrinsics

        try:
            load_intrinsics(str(intrinsics))
        except ValueError as exc:
            raise InputError(f"intrinsics={intrinsics}: {exc}") from None


@hydra.main(version_base="1.3", config_path=config_path(), config_name="predict")
@reports("predict", DatasetError, CheckpointError, PretrainedError)  # a bad file found while reading: one line
def main(cfg: DictConfig) -> None:
    check_inputs(cfg)
    run(cfg)


def cli() -> None:
    """``python -m training.predict`` and its console script (pyproject.toml [project.scripts])."""
    run_app("predict", main)


if __name__ == "__main__":
    cli()
