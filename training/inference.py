"""Deployable inference: image in, grasp points (x, y, score, approach angle) out.

:class:`GraspPointDetector` resizes an image of any size to the training resolution (the
same anisotropic resize the data loader uses, so the network sees objects at the scale
it was trained on: the reference implementation ran full resolution, padded, instead),
runs DenseRegNet, the localizer (LocNet or voting), peak detection and the angle
read-out, and maps points and angles back to the original image's pixels.

Backends: "torch" (eager) or "onnx" (onnxruntime on the graph written by
training.export_onnx, which holds DenseRegNet + localizer heatmap).
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from dataset_contract import ImagePrediction
from training.checkpoint import CheckpointError, build_model_from_checkpoint, checkpoint_input_size
from training.data.transforms import (
    angles_to_original,
    as_size,
    check_resize_mode,
    network_shape,
    pad_to_multiple,
    points_to_original,
    prepare_depth,
    resize_rgb,
    shape_to_size,
    short_side_of,
    size_to_shape,
    to_input_tensor,
    unpad,
)
from training.methods import CeDiRNetMethod, Method
from training.methods.cedirnet import DEFAULT_PEAKS, decode_outputs, run_network
from training.models.batchnorm_folding import fold_batch_norms
from training.models.flip_average import FlipAveragedRegNet, check_flips
from training.pretrained import PretrainedError, onnx_cache_path, pretrained_checkpoint

__all__ = ["DEFAULT_PEAKS", "Detections", "ExportGraph", "GraspPointDetector", "OnnxDenseRegNet",
           "build_localizer_module", "decode_outputs", "evaluate_model", "folded_regnet", "predict_dataset",
           "input_channels", "pretrained_onnx", "run_network", "to_original"]


@dataclass
class Detections:
    """Detected grasp points of one image, in ORIGINAL image pixels.

    points (K, 2) x, y pixels; scores (K,) heatmap values (higher is surer);
    angles (K,) approach angles in radians (ViCoS convention), or None when the model
    predicts no orientation.
    """

    points: np.ndarray
    scores: np.ndarray
    angles: np.ndarray | None
    image_size: tuple[int, int]  # (width, height) of the original image
    #: 3-D grasps (training.grasps3d.Grasps3D) when predict() had depth and intrinsics
    grasps: Any = None

    def __len__(self) -> int:
        return len(self.scores)

    def to_prediction(self) -> ImagePrediction:
        """The predictions-file entry; with 3-D grasps also point_m, approach_m,
        point_source, table_normal, table_offset_m and intrinsics (docs/grasps3d.md)."""
        return ImagePrediction(points=self.points, scores=self.scores, angles=self.angles,
                               image_size=self.image_size,
                               extra=self.grasps.to_json() if self.grasps is not None else {})


def build_localizer_module(localizer: str | nn.Module | None, checkpoint: str | None = None) -> nn.Module:
    """A localizer from its kind (training.localization.LOCALIZER_KINDS), or pass a module through."""
    if isinstance(localizer, nn.Module):
        return localizer.eval()
    from training.localization import build_localizer

    return build_localizer(kind=localizer or "locnet", checkpoint=checkpoint).eval()


def to_original(points: np.ndarray, scores: np.ndarray, angles: np.ndarray | None, network_shape: tuple[int, int],
                original_shape: tuple[int, int], offset: tuple[int, int] = (0, 0)) -> Detections:
    """Map one image's decoded peaks to the original image.

    ``points`` (K, 2) x, y are pixels of the network's input, which is the window at
    ``offset`` = (x0, y0) of the whole resized frame of array shape ``network_shape`` =
    (height, width) ((0, 0): the whole frame); ``original_shape`` is the source array's
    (height, width), e.g. ``rgb.shape[:2]``. The result's ``image_size`` is (width, height)."""
    frame_points = np.asarray(points, dtype=np.float64).reshape(-1, 2) + np.asarray(offset, dtype=np.float64)
    return Detections(points=points_to_original(frame_points, network_shape, original_shape), scores=scores,
                      angles=None if angles is None else angles_to_original(angles, network_shape, original_shape),
                      image_size=shape_to_size(original_shape))


def as_method(method: Any, peak_options: dict[str, Any] | None = None) -> Any:
    """A training.methods.Method as it is, or a CeDiRNet localizer module wrapped in
    :class:`training.methods.CeDiRNetMethod` (the callers that predate methods pass one)."""
    return method if isinstance(method, Method) else CeDiRNetMethod(method, peak_options)


@torch.no_grad()
def predict_dataset(model: nn.Module, localizer: Any, dataset: Any, device: torch.device | str,
                    batch_size: int = 4, threshold: float = 0.1, peak_options: dict[str, Any] | None = None,
                    num_workers: int = 0) -> dict[str, ImagePrediction]:
    """Predictions for every item of a TowelDataset (no augmentation), keyed by dataset key.

    ``localizer``: a training.methods.Method, or (CeDiRNet) the localizer module.
    Items are batched by shape (whole short_side frames of mixed aspects differ), and
    each item's peaks are mapped back through its own frame shape and crop offset."""
    from torch.utils.data import DataLoader

    from training.data.dataset import collate, shape_batches

    device = torch.device(device)
    method = as_method(localizer, peak_options).to(device)
    was_training = model.training
    model.eval()
    batches = shape_batches(dataset, batch_size) if hasattr(dataset, "item_shape") else None
    loader = (DataLoader(dataset, batch_sampler=batches, num_workers=num_workers, collate_fn=collate)
              if batches is not None else
              DataLoader(dataset, batch_size=batch_size, shuffle=False, num_workers=num_workers, collate_fn=collate))
    predictions: dict[str, ImagePrediction] = {}
    for batch in loader:
        decoded_batch = method.detect(model, batch["image"].to(device), threshold)
        frames = batch.get("network_shape") or [size_to_shape(dataset.size)] * len(batch["key"])
        offsets = batch.get("crop_offset") or [(0, 0)] * len(batch["key"])
        for key, original, frame, offset, decoded in zip(batch["key"], batch["original_shape"], frames, offsets,
                                                         decoded_batch):
            predictions[key] = to_original(*decoded, tuple(frame), tuple(original), tuple(offset)).to_prediction()
    model.train(was_training)
    return predictions


def evaluate_model(model: nn.Module, localizer: Any, dataset: Any, device: torch.device | str,
                   batch_size: int = 4, threshold: float = 0.1, eval_size: Sequence[int] | None = None,
                   candidate_threshold: float | None = None, eval_resize: str | None = None,
                   evaluate: Callable[..., dict[str, Any]] | None = None) -> dict[str, float]:
    """Validation metrics of a model on a dataset, as flat floats.

    ``localizer``: a Method or a CeDiRNet localizer. ``evaluate`` is the evaluator the
    caller hands in (evaluation.evaluate_predictions or one with the same signature):
    this package does not import the evaluation package itself. Peaks are kept down to
    ``candidate_threshold`` (default: threshold / 4) so the evaluator's score sweep can
    find the best operating point; the headline metrics use ``threshold``.
    ``eval_resize`` (default: the dataset's resize mode) says how images reach
    ``eval_size``: stretched to it (the paper), or short side at its side."""
    if evaluate is None:
        raise ValueError("evaluate_model needs evaluate=, e.g. evaluation.evaluate_predictions (the trainer gets "
                         "it from the config's evaluator node)")
    candidates = threshold / 4 if candidate_threshold is None else candidate_threshold
    eval_resize = eval_resize or getattr(dataset, "resize", "stretch")
    predictions = predict_dataset(model, localizer, dataset, device, batch_size=batch_size, threshold=candidates)
    results = evaluate(dataset.samples, predictions, eval_size=tuple(eval_size) if eval_size else None,
                       score_threshold=threshold, breakdown_tags=(), eval_resize=eval_resize)
    return {k: float(v) for k, v in results["metrics"].items() if isinstance(v, int | float)}


class OnnxDenseRegNet:
    """onnxruntime session of an exported DenseRegNet + localizer (see training.export_onnx);
    called like the torch pair, it returns (outputs dict, heatmap) as torch tensors."""

    def __init__(self, path: str | Path, threads: int | None = None) -> None:
        import onnxruntime as ort

        options = ort.SessionOptions()
        if threads:
            options.intra_op_num_threads = int(threads)
        if not Path(path).is_file():
            raise FileNotFoundError(f"{path}: ONNX model not found (write it with python -m training.export_onnx)")
        self.session = ort.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])
        self.output_names = [o.name for o in self.session.get_outputs()]

    def __call__(self, image: torch.Tensor) -> tuple[dict[str, torch.Tensor], torch.Tensor]:
        values = self.session.run(None, {"image": image.detach().cpu().numpy().astype(np.float32)})
        named = {name: torch.from_numpy(v) for name, v in zip(self.output_names, values)}
        heatmap = named.pop("heatmap")
        return named, heatmap


def input_channels(channels: str) -> int:
    """The network's input channels for a detector's ``channels`` ("rgb" or "rgbd")."""
    return 4 if channels == "rgbd" else 3


def folded_regnet(model: nn.Module, channels: str) -> nn.Module:
    """DenseRegNet's inference copy with its BatchNorms folded (0.92x the time of the trained
    module for the CPU MobileNetV2), checked against it on a small input drawn from a
    generator of its own, so building a detector leaves the global RNG alone."""
    in_channels = getattr(model, "in_channels", input_channels(channels))
    example = torch.rand(1, in_channels, 64, 64, generator=torch.Generator().manual_seed(0))
    parameter = next(model.parameters(), None)
    return fold_batch_norms(model, example_input=example if parameter is None else example.to(parameter.device))


class ExportGraph(nn.Module):
    """DenseRegNet followed by the localizer, with flat tensor outputs for ONNX
    (:meth:`GraspPointDetector.export_onnx`; training.export_onnx is its CLI)."""

    def __init__(self, model: nn.Module, localizer: nn.Module) -> None:
        super().__init__()
        self.model = model
        self.localizer = localizer

    def forward(self, image: torch.Tensor) -> tuple[torch.Tensor, ...]:
        outputs = self.model(image)
        heatmap = self.localizer(outputs["direction"])
        if "orientation" in outputs:
            return outputs["direction"], outputs["orientation"], heatmap
        return outputs["direction"], heatmap


def stored_flips(config: dict[str, Any], path: str | Path) -> int:
    """A checkpoint's ``inference.test_time_flips`` (1 when it has none)."""
    flips = (config.get("inference") or {}).get("test_time_flips", 1)
    try:
        return check_flips(flips)
    except ValueError as error:
        raise CheckpointError(path, f"inference.test_time_flips: {error}") from None


class GraspPointDetector:
    """Detect towel corners (grasp points) and approach angles in RGB or RGB-D images.

    Build it with :meth:`from_pretrained` (a detector towelgrasp ships) or
    :meth:`from_checkpoint` (a run of your own); call :meth:`predict` per image.

    Args:
        model: DenseRegNet in eval mode (ignored with an ONNX ``runner``).
        localizer: direction (B, 3, H, W) -> heatmap (B, 1, H, W).
        size: the training input size, an int (square) or (width, height) like
            ``data.size`` (kept as ``self.size``, always (width, height)).
        channels: "rgb" or "rgbd"; max_depth_m and depth_encoding: the training data's
            depth input (dataset_contract.depth).
        resize: the training data's resize mode: "stretch" (every frame to ``size``) or
            "short_side" (short side to ``size``, the whole frame run at its aspect).
        threshold: minimum heatmap score of a detection.
        runner: optional ONNX runner replacing model + localizer.
        test_time_flips: 1 (off), 2 or 4: DenseRegNet's fields averaged over that many
            mirror images of each input (training.models.flip_average), one network pass
            each; CeDiRNet only. A threshold picked without them does not carry over.
    """

    def __init__(self, model: nn.Module | None, localizer: nn.Module | None, size: int | Sequence[int],
                 channels: str, max_depth_m: float = 2.0, threshold: float = 0.1, device: str | torch.device = "cpu",
                 peak_options: dict[str, Any] | None = None, runner: OnnxDenseRegNet | None = None,
                 depth_encoding: str = "absolute", resize: str = "stretch", method: Any = None,
                 test_time_flips: int = 1) -> None:
        self.device = torch.device(device)
        self.test_time_flips = check_flips(test_time_flips)
        if self.test_time_flips > 1 and (method is not None or runner is not None):
            raise ValueError("test_time_flips > 1 works for CeDiRNet with its torch network only (a baseline "
                             "method's outputs, or an ONNX graph exported without flips, cannot be mirrored here)")
        # NHWC: 1.4x faster for the CPU demo model, 1.05x for ConvNeXt-B at 768 (this CPU).
        if model is not None and localizer is not None and runner is None:
            model = folded_regnet(model, channels)
            if self.test_time_flips > 1:
                model = FlipAveragedRegNet(model, self.test_time_flips)
        self.model = model.to(self.device, memory_format=torch.channels_last).eval() if model is not None else None
        # a folded copy: the caller's module is left as it is (training.models.batchnorm_folding)
        self.localizer = fold_batch_norms(localizer).to(self.device) if localizer is not None else None
        self.resize = check_resize_mode(resize)
        self.size = as_size(short_side_of(size) if resize == "short_side" else size)
        self.channels = channels
        self.max_depth_m = float(max_depth_m)
        self.depth_encoding = depth_encoding
        self.threshold = float(threshold)
        self.peak_options = peak_options
        self.runner = runner
        if runner is None and (self.model is None or (self.localizer is None and method is None)):
            raise ValueError("GraspPointDetector needs a model and a localizer (or a method), or an ONNX runner")
        #: how outputs become detections (training.methods); CeDiRNet's wraps the localizer
        self.method = (method if method is not None
                       else as_method(self.localizer, peak_options) if self.localizer is not None else None)
        if self.method is not None:
            self.method.to(self.device)

    @classmethod
    def from_checkpoint(cls, path: str | Path, device: str | torch.device = "cpu",
                        localizer: str | nn.Module | None = None, localizer_checkpoint: str | None = None,
                        threshold: float | None = None, backend: str = "torch", onnx_path: str | Path | None = None,
                        peak_options: dict[str, Any] | None = None, test_time_flips: int | None = None
                        ) -> GraspPointDetector:
        """Load a training checkpoint (weights_only=True).

        ``localizer``: None uses the one the model was trained with (the run config's
        localizer node); a kind ("locnet", "locnet_lite", "voting") replaces the node's kind
        and keeps its distance gate; a module is used as it is. ``threshold``: None uses the
        run's peak threshold, or the one stored for the kind given (``trainer.kind_thresholds``,
        which the demo's detector file holds). ``backend="onnx"`` runs ``onnx_path`` (default:
        the checkpoint path with .onnx) with onnxruntime. ``test_time_flips``: None uses
        the file's ``inference.test_time_flips`` (a demo detector stores the flips its
        threshold was picked with), else 1; an ONNX graph holds the file's flips, so with
        ``backend="onnx"`` only those are accepted.
        """
        if backend not in ("torch", "onnx"):
            raise ValueError(f"backend must be 'torch' or 'onnx', got {backend!r}")
        model, state = build_model_from_checkpoint(path, map_location="cpu")
        data = state.get("data")
        if not data:
            raise CheckpointError(path, "checkpoint has no 'data' entry (input size and channels)")
        config = state.get("config") or {}
        method = cls._baseline_method(config)
        localizer_module = cls._localizer(localizer, localizer_checkpoint, config) if method is None else None
        if threshold is None:
            trainer = config.get("trainer") or {}
            by_kind = trainer.get("kind_thresholds") or {}
            threshold = float(by_kind[localizer] if isinstance(localizer, str) and localizer in by_kind
                              else trainer.get("peak_threshold", 0.1))
        runner = None
        if backend == "onnx":
            runner = OnnxDenseRegNet(onnx_path or Path(path).with_suffix(".onnx"))
        stored = stored_flips(config, path)
        if runner is not None:  # the graph was exported with the file's flips and runs them itself
            if test_time_flips not in (None, stored):
                raise CheckpointError(path, f"test_time_flips={test_time_flips}: its ONNX graph runs the {stored} "
                                            "flips of inference.test_time_flips; export a graph of a detector "
                                            "built with the flips you want, or use backend=torch")
            test_time_flips = 1
        elif test_time_flips is None:
            test_time_flips = stored
        return cls(model, localizer_module, size=checkpoint_input_size(data, path), channels=data["channels"],
                   max_depth_m=data.get("max_depth_m", 2.0), threshold=threshold, device=device,
                   peak_options=peak_options, runner=runner,
                   depth_encoding=data.get("depth_encoding", "absolute"),
                   resize=data.get("resize", "stretch"),  # older checkpoints: the paper's stretch
                   method=method, test_time_flips=test_time_flips)

    @classmethod
    def from_pretrained(cls, name: str = "rgbd", device: str | torch.device = "cpu", backend: str = "torch",
                        threshold: float | None = None, localizer: str | nn.Module | None = None,
                        test_time_flips: int | None = None) -> GraspPointDetector:
        """A detector towelgrasp ships (training.pretrained, docs/model_card.md): "rgbd" takes
        RGB and depth in millimetres, "rgb" the colour image alone. Its files are checked
        against the registry's SHA-256 before they are read; ``threshold`` None uses the one
        picked on its training images, ``test_time_flips`` None the flips it was picked with."""
        checkpoint = pretrained_checkpoint(name)
        onnx_path = pretrained_onnx(name) if backend == "onnx" else None
        return cls.from_checkpoint(checkpoint, device=device, localizer=localizer, threshold=threshold,
                                   backend=backend, onnx_path=onnx_path, test_time_flips=test_time_flips)

    @staticmethod
    def _baseline_method(config: dict[str, Any]) -> Any:
        """The run's method when it is not CeDiRNet (whose decoding needs the localizer
        chosen at load time); None for CeDiRNet and for checkpoints that predate methods."""
        node = config.get("method")
        if not isinstance(node, dict) or node.get("_target_", "").endswith("CeDiRNetMethod"):
            return None
        from hydra.utils import instantiate

        return instantiate(node)

    @staticmethod
    def _localizer(localizer: str | nn.Module | None, checkpoint: str | None, config: dict[str, Any]) -> nn.Module:
        """The run's localizer node, with ``localizer`` (a kind) and ``checkpoint`` swapped in
        when given: a kind changes what turns the field into a heatmap, not the run's distance
        gate, whose strength was picked for the regressor's own distance channel."""
        node = config.get("localizer")
        if isinstance(localizer, nn.Module) or not (isinstance(node, dict) and "_target_" in node):
            return build_localizer_module(localizer, checkpoint)
        from hydra.utils import instantiate

        if localizer is None and checkpoint is None:
            return instantiate(node).eval()
        if not str(node["_target_"]).endswith("build_localizer"):
            return build_localizer_module(localizer, checkpoint)  # a node this code cannot edit
        # a new kind does not inherit the old kind's weights: its checkpoint is the one given, or its own
        swaps = {"checkpoint": checkpoint, **({"kind": localizer} if localizer is not None else {})}
        return instantiate({**node, **swaps}).eval()

    def network_shape(self, original_shape: tuple[int, int]) -> tuple[int, int]:
        """Array shape (height, width) the network sees a frame of array shape
        ``original_shape`` = (height, width) at."""
        return network_shape(original_shape, self.size, self.resize)

    def export_onnx(self, out: str | Path, opset: int = 17) -> Path:
        """Write this detector's network (DenseRegNet + localizer heatmap, the copies it runs)
        as an ONNX graph with dynamic batch, height and width, atomically; returns ``out``.
        Peak picking and the angle read-out stay in Python (cheap and data-dependent)."""
        if self.model is None or self.localizer is None:
            raise ValueError("only a CeDiRNet detector with its torch network can be exported to ONNX")
        graph = ExportGraph(self.model, self.localizer).eval()
        # the shape class the detector feeds (self.size is (width, height))
        example = pad_to_multiple(torch.zeros(1, input_channels(self.channels), *size_to_shape(self.size),
                                              device=self.device))
        with torch.no_grad():
            names = ["direction", "orientation", "heatmap"] if len(graph(example)) == 3 else ["direction", "heatmap"]
        out = Path(out)
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = out.with_name(f".{out.name}.tmp")
        dynamic = {0: "batch", 2: "height", 3: "width"}  # short_side frames vary in width (or height)
        with warnings.catch_warnings():  # the tracer's notes on shape checks are expected
            warnings.simplefilter("ignore", torch.jit.TracerWarning)
            warnings.simplefilter("ignore", DeprecationWarning)
            torch.onnx.export(graph, (example,), str(tmp), input_names=["image"], output_names=names,
                              opset_version=opset, dynamic_axes={"image": dynamic, **{n: dynamic for n in names}},
                              dynamo=False)
        tmp.replace(out)
        return out

    def preprocess(self, rgb: np.ndarray, depth: np.ndarray | None) -> torch.Tensor:
        """(H, W, 3) uint8 RGB (+ (H, W) depth in mm) -> (1, C, h, w) network input, (h, w)
        = :meth:`network_shape` (unpadded; :meth:`forward` pads)."""
        rgb = np.asarray(rgb)
        if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
            raise ValueError(f"rgb must be a (H, W, 3) uint8 array, got {rgb.dtype} {rgb.shape}")
        shape = self.network_shape(rgb.shape[:2])
        depth_input = None
        if self.channels == "rgbd":
            if depth is None:
                raise ValueError("this detector was trained on RGB-D: pass depth= (H, W) in millimetres")
            depth = np.asarray(depth)
            if depth.shape != rgb.shape[:2]:
                raise ValueError(f"depth shape {depth.shape} does not match the image {rgb.shape[:2]}")
            depth_input = prepare_depth(depth, shape, self.max_depth_m, self.depth_encoding)
        return to_input_tensor(resize_rgb(rgb, shape), depth_input)[None]

    @torch.no_grad()
    def forward(self, image: torch.Tensor) -> tuple[dict[str, torch.Tensor], torch.Tensor]:
        """(B, C, h, w), any h, w -> (DenseRegNet outputs, heatmap (B, 1, h, w)); padded to
        the network stride and cropped back (:func:`run_network`) for either backend."""
        if self.runner is not None:
            height, width = image.shape[-2:]
            outputs, heatmap = self.runner(pad_to_multiple(image))
            return {k: unpad(v, (height, width)) for k, v in outputs.items()}, unpad(heatmap, (height, width))
        return run_network(self.model, self.localizer, image.to(self.device))

    @torch.no_grad()
    def predict(self, rgb: np.ndarray, depth: np.ndarray | None = None, intrinsics: Any = None) -> Detections:
        """Detections for one image; points and angles in the image's own pixels.

        With ``intrinsics`` (a training.grasps3d.CameraIntrinsics, a mapping with fx, fy,
        cx, cy, a conf/camera preset name such as "realsense", or a JSON/YAML file) and
        ``depth`` (mm, also for an RGB model), ``Detections.grasps`` holds the 3-D grasps:
        camera-frame points, approach vectors in the fitted table plane and the table
        normal (training.grasps3d.lift_grasps, docs/grasps3d.md)."""
        if intrinsics is not None and depth is None:
            raise ValueError("3-D grasps (intrinsics=) need depth= (H, W) in millimetres")
        image = self.preprocess(rgb, depth)
        original = tuple(np.asarray(rgb).shape[:2])
        if self.runner is None and self.localizer is None:  # a baseline method
            points, scores, angles = self.method.detect(self.model, image.to(self.device), self.threshold)[0]
        else:
            outputs, heatmap = self.forward(image)
            points, scores, angles = decode_outputs(outputs, heatmap, self.threshold, self.peak_options)[0]
        detections = to_original(points, scores, angles, tuple(image.shape[-2:]), original)
        if intrinsics is not None:
            from training.grasps3d import lift_grasps

            depth = np.asarray(depth)
            if depth.shape != original:
                raise ValueError(f"depth shape {depth.shape} does not match the image {original}")
            detections.grasps = lift_grasps(detections.points, detections.angles, depth, intrinsics)
        return detections


def pretrained_onnx(name: str, folder: str | Path | None = None, cache: str | Path | None = None) -> Path:
    """The ONNX graph of shipped detector ``name``, exported from its verified checkpoint on
    first use (into ``cache``, default training.pretrained.cache_dir()) and reused afterwards."""
    checkpoint, graph = onnx_cache_path(name, folder, cache)
    if not graph.is_file():  # the export is written atomically, so a file that is there is whole
        try:
            GraspPointDetector.from_checkpoint(checkpoint, device="cpu").export_onnx(graph)
        except OSError as err:
            raise PretrainedError(f"{graph}: cannot write the ONNX export of detector {name!r} ({err})") from None
    return graph
