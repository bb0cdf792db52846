"""``python -m training.web [checkpoint=runs/demo/train/last.pt]``: a small web page around
:class:`~training.inference.GraspPointDetector` (by default the shipped detectors).

Drop or choose a photo (.jpg/.png) and, optionally, its depth (.npy in mm, or a 16-bit .png
in mm) and a camera (a conf/camera preset, or fx fy cx cy); the page shows the detections
drawn on the photo (dataset_contract.overlays: a red dot, the approach arrow and the score
per detection), a table of them (with the 3-D grasp point and approach vector when depth
and a camera are given, training.grasps3d) and the predictions JSON
(``towelgrasp-predictions/1``, docs/formats.md) to download. Served with NiceGUI (the
``web`` extra: ``pip install -e '.[web]'``) on ``host:port`` (default 127.0.0.1:8080).

The page logic is :func:`analyse` (bytes in, overlay PNG and predictions JSON out), which
needs no web library; :func:`serve` builds the page.
"""

from __future__ import annotations

import base64
import io
import json
import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import hydra
import numpy as np
from omegaconf import DictConfig

from dataset_contract import DatasetError
from dataset_contract.cli import InputError, check_file, check_given, check_positive_number, reports, run_app
from dataset_contract.predictions import predictions_to_json
from dataset_contract.reader import as_depth_map
from dataset_contract.resources import config_path
from training.checkpoint import CheckpointError
from training.pretrained import PretrainedError

#: Names the camera selector offers besides the conf/camera presets.
NO_CAMERA = "none (2-D only)"
CUSTOM_CAMERA = "custom: fx fy cx cy"


def camera_choices() -> list[str]:
    """The selector's options: none, the fixed presets of conf/camera, custom."""
    from training.grasps3d import CAMERA_PRESETS_DIR, CameraIntrinsics

    presets = []
    for path in sorted(CAMERA_PRESETS_DIR.glob("*.yaml")):
        try:
            CameraIntrinsics.from_preset(path.stem)
        except ValueError:  # a drawn (per-sample) camera
            continue
        presets.append(path.stem)
    return [NO_CAMERA, *presets, CUSTOM_CAMERA]


def parse_intrinsics(choice: str | None, custom: str | None = None) -> Any:
    """The selector's value -> what GraspPointDetector.predict takes (None: 2-D only).
    ``custom``: "fx fy cx cy" (commas allowed)."""
    if choice is None or choice == NO_CAMERA:
        return None
    if choice == CUSTOM_CAMERA:
        values = (custom or "").replace(",", " ").split()
        try:
            fx, fy, cx, cy = (float(v) for v in values)
        except ValueError:
            raise ValueError(f"custom camera: expected four numbers 'fx fy cx cy', got {custom!r}") from None
        return {"fx": fx, "fy": fy, "cx": cx, "cy": cy}
    return choice


def read_image_bytes(data: bytes, name: str = "image") -> np.ndarray:
    """An uploaded photo -> (H, W, 3) uint8 RGB."""
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(io.BytesIO(data)) as image:
            return np.asarray(image.convert("RGB"))
    except (UnidentifiedImageError, OSError, SyntaxError) as exc:
        raise DatasetError(name, f"not a readable image ({exc})") from None


def read_depth_bytes(data: bytes, name: str) -> np.ndarray:
    """An uploaded depth map -> (H, W) float32 millimetres: ``.npy`` (any numeric dtype, mm)
    or an image (16-bit PNG/TIFF in mm, as RealSense and Kinect tools save them)."""
    if name.lower().endswith(".npy"):
        try:
            depth = np.load(io.BytesIO(data), allow_pickle=False)
        except (ValueError, OSError, EOFError) as exc:
            raise DatasetError(name, f"unreadable .npy depth ({exc})") from None
    else:
        from PIL import Image, UnidentifiedImageError

        try:
            with Image.open(io.BytesIO(data)) as image:
                depth = np.asarray(image)
        except (UnidentifiedImageError, OSError, SyntaxError) as exc:
            raise DatasetError(name, f"not a depth image ({exc}); use .npy or a 16-bit .png in mm") from None
    return as_depth_map(depth, name)


@dataclass
class Analysis:
    """What the page shows for one photo."""

    overlay_png: bytes
    predictions: dict[str, Any]  # the predictions file's JSON object (one image)
    rows: list[dict[str, Any]]  # one per detection, for the table
    message: str

    @property
    def overlay_data_url(self) -> str:
        return "data:image/png;base64," + base64.b64encode(self.overlay_png).decode("ascii")

    @property
    def predictions_text(self) -> str:
        """The JSON, indented, with each innermost list of numbers on one line."""
        text = json.dumps(self.predictions, indent=1)
        return re.sub(r"\[\s+([^\[\]{}\"]*?)\s+\]", lambda m: "[" + " ".join(m.group(1).split()) + "]", text)


def analyse(detector: Any, image_bytes: bytes, image_name: str = "photo.png", depth_bytes: bytes | None = None,
            depth_name: str | None = None, intrinsics: Any = None, checkpoint: str | None = None) -> Analysis:
    """Run ``detector`` on an uploaded photo (and depth): the overlay, the predictions JSON
    and a row per detection. ``intrinsics`` (as GraspPointDetector.predict takes them) adds
    the 3-D grasps; it needs the depth. ``detector`` may map "rgb"/"rgbd" to the shipped
    detectors: the RGB-D one runs when the depth was given."""
    from PIL import Image

    from dataset_contract.overlays import draw_overlay

    rgb = read_image_bytes(image_bytes, image_name)
    depth = None
    if depth_bytes is not None:
        depth = read_depth_bytes(depth_bytes, depth_name or "depth")
        if depth.shape != rgb.shape[:2]:
            raise DatasetError(depth_name or "depth", f"depth is {depth.shape[1]}x{depth.shape[0]} but the photo is "
                                                      f"{rgb.shape[1]}x{rgb.shape[0]}")
    if isinstance(detector, Mapping):
        name = "rgbd" if depth is not None and "rgbd" in detector else "rgb"
        detector, checkpoint = detector[name], f"pretrained:{name}"
    if detector.channels == "rgbd" and depth is None:
        raise DatasetError(image_name, "this model was trained on RGB-D: add the photo's depth "
                                       "(.npy or 16-bit .png, mm)")
    if intrinsics is not None and depth is None:
        intrinsics = None
        note = " (a camera without depth: 2-D only; add the depth for 3-D grasps)"
    else:
        note = ""
    detections = detector.predict(rgb, depth, intrinsics=intrinsics)
    prediction = detections.to_prediction()
    overlay = draw_overlay(rgb, np.zeros((0, 4)), prediction)
    buffer = io.BytesIO()
    Image.fromarray(overlay).save(buffer, format="PNG")
    predictions = predictions_to_json({image_name: prediction},
                                      meta={"checkpoint": checkpoint, "threshold": detector.threshold,
                                            "depth": depth_name if depth is not None else None,
                                            "intrinsics": intrinsics if isinstance(intrinsics, str | dict) else None})
    entry = predictions["images"][image_name]
    rows = []
    for k in range(len(detections)):
        row: dict[str, Any] = {"#": k + 1, "score": round(float(detections.scores[k]), 3),
                               "x": round(float(detections.points[k, 0]), 1),
                               "y": round(float(detections.points[k, 1]), 1)}
        if detections.angles is not None:
            row["angle_deg"] = round(float(np.degrees(detections.angles[k])), 1)
        if "point_m" in entry:
            point, approach = entry["point_m"][k], entry["approach_m"][k]
            row["point_m"] = "-" if point is None else " ".join(f"{v:+.3f}" for v in point)
            row["approach"] = "-" if approach is None else " ".join(f"{v:+.2f}" for v in approach)
            row["from"] = entry["point_source"][k]
        rows.append(row)
    message = f"{len(detections)} detection{'s' if len(detections) != 1 else ''} " \
              f"(threshold {detector.threshold:.2f}, {checkpoint or 'model'}) in {rgb.shape[1]}x{rgb.shape[0]}{note}"
    return Analysis(overlay_png=buffer.getvalue(), predictions=predictions, rows=rows, message=message)


def serve(detector: Any, host: str = "127.0.0.1", port: int = 8080, checkpoint: str | None = None,
          default_camera: str | None = None, title: str = "towelgrasp", max_upload_mb: float = 64.0) -> None:
    """Build the page and serve it (blocks)."""
    from nicegui import run, ui

    choices = camera_choices()
    default = default_camera if default_camera in choices else NO_CAMERA

    def page() -> None:
        state: dict[str, Any] = {"image": None, "depth": None, "analysis": None}
        ui.page_title(title)
        with ui.column().classes("w-full max-w-6xl mx-auto p-4 gap-3"):
            ui.label("towelgrasp: towel corners and approach directions").classes("text-2xl font-semibold")
            ui.label("Drop a photo (.jpg/.png) below, or click to choose one. Optional: its depth map (.npy or "
                     "16-bit .png, millimetres) and the camera, for 3-D grasp points in the camera frame.") \
                .classes("text-gray-600")
            with ui.row().classes("w-full gap-4 items-start"):
                photo = ui.upload(label="Photo", auto_upload=True, max_file_size=int(max_upload_mb * 2**20),
                                  on_upload=lambda e: on_file(e, "image")).props('accept=".jpg,.jpeg,.png"') \
                    .classes("w-72").props("data-testid=photo")
                depth = ui.upload(label="Depth (optional)", auto_upload=True,
                                  max_file_size=int(max_upload_mb * 2**20),
                                  on_upload=lambda e: on_file(e, "depth")).props('accept=".npy,.png,.tif,.tiff"') \
                    .classes("w-72").props("data-testid=depth")
                with ui.column().classes("gap-1"):
                    camera = ui.select(choices, value=default, label="Camera",
                                       on_change=lambda _: refresh()).classes("w-64").props("data-testid=camera")
                    custom = ui.input("fx fy cx cy (custom camera)").classes("w-64").props("data-testid=custom")
                    custom.bind_visibility_from(camera, "value", value=CUSTOM_CAMERA)
                    ui.button("Run again", on_click=lambda: refresh()).props("data-testid=run")
            status = ui.label("No photo yet.").props("data-testid=status")
            result = ui.image().classes("w-full max-w-4xl border").props("data-testid=result")
            result.set_visibility(False)
            download = ui.button("Download predictions JSON", icon="download",
                                 on_click=lambda: ui.download.content(state["analysis"].predictions_text,
                                                                      "predictions.json", "application/json")) \
                .props("data-testid=download")
            download.set_enabled(False)
            table = ui.table(rows=[], columns=[]).classes("w-full max-w-4xl").props("data-testid=detections")
            table.set_visibility(False)
            with ui.expansion("Predictions JSON", value=True).classes("w-full max-w-4xl"):
                code = ui.code("", language="json").classes("w-full").props("data-testid=json")
        _ = (photo, depth)

        async def on_file(event: Any, slot: str) -> None:
            state[slot] = (await event.file.read(), event.file.name)
            await refresh()

        async def refresh() -> None:
            if state["image"] is None:
                return
            image_bytes, image_name = state["image"]
            depth_bytes, depth_name = state["depth"] or (None, None)
            status.set_text("Detecting ...")
            try:
                intrinsics = parse_intrinsics(camera.value, custom.value)
                analysis = await run.io_bound(analyse, detector, image_bytes, image_name, depth_bytes, depth_name,
                                              intrinsics, checkpoint)
            except (DatasetError, ValueError) as exc:
                status.set_text(f"Error: {exc}")
                return
            state["analysis"] = analysis
            result.set_source(analysis.overlay_data_url)
            result.set_visibility(True)
            columns = [{"name": key, "label": key, "field": key} for key in (analysis.rows[0] if analysis.rows
                                                                              else {"#": 0})]
            table.columns, table.rows = columns, analysis.rows
            table.set_visibility(bool(analysis.rows))
            table.update()
            code.set_content(analysis.predictions_text)
            download.set_enabled(True)
            status.set_text(analysis.message)

    ui.run(root=page, host=host, port=int(port), title=title, reload=False, show=False,
           show_welcome_message=True, favicon="🧺")


USAGE = "python -m training.web [checkpoint=pretrained|FILE] [port=8080] [host=127.0.0.1] [intrinsics=realsense]"
PRETRAINED = "pretrained"


def load_detectors(cfg: DictConfig) -> Any:
    """The page's detector: a run's checkpoint, one shipped detector (``pretrained:rgb``), or,
    for plain ``pretrained``, every shipped one by channels (RGB-D when a depth is uploaded)."""
    from training.inference import GraspPointDetector
    from training.pretrained import read_registry

    options = dict(device=cfg.device, localizer=cfg.localizer_kind, threshold=cfg.threshold, backend=cfg.backend)
    text = str(cfg.checkpoint)
    if text == PRETRAINED:
        return {name: GraspPointDetector.from_pretrained(name, **options) for name in sorted(read_registry())}
    if text.startswith(PRETRAINED + ":"):
        return GraspPointDetector.from_pretrained(text.split(":", 1)[1], **options)
    return GraspPointDetector.from_checkpoint(cfg.checkpoint, onnx_path=cfg.onnx_path, **options)


def check_inputs(cfg: DictConfig) -> None:
    """Raise InputError naming the key that is missing or out of range, before the model is
    loaded or a server started."""
    check_given(cfg, ("checkpoint",), USAGE)
    text = str(cfg.checkpoint)
    if text == PRETRAINED or text.startswith(PRETRAINED + ":"):
        from training.pretrained import entry, read_registry

        try:
            shipped = read_registry()
            if text != PRETRAINED:
                entry(text.split(":", 1)[1])
            elif "rgb" not in shipped:
                raise PretrainedError("no shipped RGB detector in this installation; pass checkpoint=FILE")
        except PretrainedError as err:
            raise InputError(f"checkpoint={text}: {err}") from None
    else:
        check_file("checkpoint", cfg.checkpoint, "checkpoint file")
    port = cfg.port
    if isinstance(port, bool) or not isinstance(port, int) or not 1 <= port <= 65535:
        raise InputError(f"port must be an integer 1-65535, got {port!r}")
    check_positive_number("max_upload_mb", cfg.max_upload_mb, allow_none=False)
    if cfg.backend not in ("torch", "onnx"):
        raise InputError(f"backend must be 'torch' or 'onnx', got {cfg.backend!r}")
    if cfg.intrinsics is not None:
        from training.grasps3d import load_intrinsics

        try:
            load_intrinsics(str(cfg.intrinsics))
        except ValueError as exc:
            raise InputError(f"intrinsics={cfg.intrinsics}: {exc}") from None
        presets = camera_choices()[1:-1]
        if str(cfg.intrinsics) not in presets:
            raise InputError(f"intrinsics={cfg.intrinsics}: the page's camera selector starts on a conf/camera preset "
                             f"({', '.join(presets)}); enter another camera on the page as '{CUSTOM_CAMERA}'")
    try:
        import nicegui  # noqa: F401
    except ImportError:
        raise InputError("the web page needs NiceGUI: pip install -e '.[web]' -c constraints/cpu.txt") from None


@hydra.main(version_base="1.3", config_path=config_path(), config_name="web")
@reports("web", CheckpointError, PretrainedError)  # a corrupt or foreign checkpoint: one line naming the file
def main(cfg: DictConfig) -> None:
    check_inputs(cfg)
    serve(load_detectors(cfg), host=cfg.host, port=cfg.port, checkpoint=str(cfg.checkpoint),
          default_camera=cfg.intrinsics, title=cfg.title, max_upload_mb=cfg.max_upload_mb)


def cli() -> None:
    """``python -m training.web`` and its console script (pyproject.toml [project.scripts])."""
    run_app("web", main)


if __name__ == "__main__":
    cli()
