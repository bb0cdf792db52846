"""A torch Dataset over canonical towel datasets (synthetic and the real ViCoS one).

Each item is the network input, the dense targets of training.targets, and the labels
scaled to the input. Two resize modes (``resize``, see training.data.transforms):

* ``stretch``, the paper's: every frame becomes exactly ``size`` (1920x1080 -> 768x768),
  corners scaled per axis and angles recomputed from both scaled label points.
* ``short_side``: the short side becomes ``size`` and the aspect stays (910x512 ->
  455x256). With ``crop`` (training) an item is a random size x size window of that
  frame, the labels shifted into it and those outside dropped, so a batch has one shape;
  without (validation, prediction) an item is the whole frame, and batches are formed
  from frames of one shape (:func:`shape_batches`).
"""

from __future__ import annotations

import functools
import hashlib
import json
import warnings
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch.utils.data import Dataset

from dataset_contract import DatasetError, Sample, filter_samples, load_depth_mm, load_rgb, open_dataset
from dataset_contract.depth import CHANNEL_MODES, DEPTH_ENCODINGS
from dataset_contract.reader import read_image_size
from dataset_contract.split_config import load_split, split_from_config
from dataset_contract.splits import Split
from training.data.augmentation import GeometricAugmentation, PaperAugmentation, ScaleAugmentation, sample_generator
from training.data.cache import ResizedImageCache, cache_fingerprint
from training.data.transforms import (
    as_size,
    check_resize_mode,
    crop_labels,
    network_shape,
    prepare_depth,
    random_crop_offset,
    resize_rgb,
    scale_points_corners,
    short_side_of,
    size_to_shape,
    to_input_tensor,
)


def resolve_split(split: str | Mapping[str, Any] | Split | None) -> Split | None:
    """A split from its conf/split name, a config mapping, or a Split (None: every sample)."""
    if split is None or isinstance(split, Split):
        return split
    if isinstance(split, str):
        return load_split(split)
    return split_from_config(dict(split))


def file_stamp(path: Path) -> tuple[int, int]:
    """(size, modification time in ns): how a cache tells that a file was rewritten."""
    status = path.stat()
    return int(status.st_size), int(status.st_mtime_ns)


def tag_weights(samples: Sequence[Sample], weights_by_tag: Mapping[str, Mapping[str, float]]) -> list[float]:
    """Each sample's draw weight: the product, over the tags named, of its value's weight (1 for
    a value not listed). Why by tag: the classes a detector fails on (a folded towel's fold ends
    look like corners) can be shown more often without generating, or duplicating, data."""
    # Tag values are strings (ViCoS's configurations are "0".."9"); YAML reads `8:` as an int key.
    table: dict[str, dict[str, float]] = {}
    for tag, by_value in weights_by_tag.items():
        if not hasattr(by_value, "items"):
            raise ValueError(f"data sample_weights.{tag} must map tag values to weights, got {by_value!r}")
        present = {str(sample.tags.get(tag)) for sample in samples if tag in sample.tags}
        for value, weight in by_value.items():
            if isinstance(weight, bool) or not isinstance(weight, (int, float)) or not weight >= 0:
                raise ValueError(f"data sample_weights.{tag}.{value} must be a number >= 0, got {weight!r}")
            if str(value) not in present:  # a typo weighs nothing: say so (a subset may lack a class, so no error)
                warnings.warn(f"data sample_weights.{tag}.{value}: no sample of {samples[0].root if samples else '?'} "
                              f"has {tag}={value}, so it weighs nothing (the samples' values: "
                              f"{', '.join(sorted(present)) or 'none, no sample has the tag'})", stacklevel=2)
        table[str(tag)] = {str(value): float(weight) for value, weight in by_value.items()}
    weights = []
    for sample in samples:
        weight = 1.0
        for tag, by_value in table.items():
            weight *= by_value.get(str(sample.tags.get(tag)), 1.0)
        weights.append(weight)
    if not any(weight > 0 for weight in weights):
        raise ValueError(f"data sample_weights {dict(weights_by_tag)} give every sample weight 0")
    return weights


class TowelDataset(Dataset):
    """Items for training and validation.

    Args:
        root: dataset folder in the canonical layout.
        split: conf/split name ("train", "test", "novel_cloth", "all"...), a mapping with
            name/include/exclude, or None for every sample.
        size: network input size, an int (square) or (width, height) under ``stretch``;
            the short side (an int or a square size) under ``short_side``.
        channels: "rgb" or "rgbd" (depth as the 4th channel, normalised to [0, 1]).
        augmentation: photometric augmentation, or None (validation).
        geometric: optional flips/transposition (not in the paper; the CPU demo uses it).
        seed: seed of the per-sample augmentation generators.
        max_depth_m: depth mapped to 1.0 (see dataset_contract.normalise_depth).
        depth_encoding: "absolute" (the paper: metres / max_depth_m) or "table_height"
            (height above the fitted table plane; see dataset_contract.depth).
        cache_dir: folder for a disk cache of resized inputs (None: decode every time).
        limit: keep only the first ``limit`` samples (quick runs, tests).
        with_targets: compute the dense training targets (off for pure inference).
        resize: "stretch" (the paper: exactly ``size``) or "short_side" (aspect kept).
        crop: under ``short_side``, a random size x size window per (seed, epoch, index)
            instead of the whole frame (training: a batch needs one shape). Ignored under
            ``stretch``, whose frames already have one shape.
        crop_size: the side of that window when it differs from ``size`` (None: ``size``).
            A window smaller than the short side keeps the step cost of a small input while
            the frame keeps its detail: a towel a tenth of a 455x256 frame is 45 px wide, at
            short side 384 it is 68 px.
        scale: an optional random zoom of the frame before the crop (not in the paper;
            training.data.ScaleAugmentation); needs ``crop``.
        sample_weights: how often training draws each sample, by its tags: {tag: {value:
            weight}}, e.g. {"configuration": {"fold_1x": 2.0, "fold_2x": 2.0}}; a sample's
            weight is the product over the tags named (1 for a value not listed). None: every
            sample once an epoch, shuffled. With weights an epoch is as many draws, with
            replacement (training.data.sampler.EpochSampler).
        targets: the method's per-item target builder, (corners (N, 2), angles (N,),
            size = (width, height)) -> {name: tensor} (training.methods.Method.target_builder);
            None: CeDiRNet-3DoF's dense fields (training.targets.make_targets).

    An item, for ``dataset[(epoch, index)]`` or ``dataset[index]`` (epoch 0)::

        image          (C, H, W) float32   RGB in [0, 1] (+ depth in [0, 1])
        targets        dict of the method's target tensors (default: training.targets at (H, W))
        corners        (N, 2) float32      x, y in item pixels (only corners inside the item)
        angles         (N,) float32        radians, ViCoS convention, in the resized image
        index          int; key str
        original_shape (height, width) of the source image (an array shape)
        network_shape  (height, width) of the whole resized frame the item was cut from (with
                       ``scale``, of the zoomed frame, which maps to no original image)
        crop_offset    (x0, y0) of the item in that frame ((0, 0) without a crop)

    An item pixel (x, y) is frame pixel (x + x0, y + y0); the frame maps to the original
    image by the resize of ``network_shape`` (training.data.transforms.points_to_original).
    ``self.size`` is (width, height), like every size; shapes are (height, width).
    """

    def __init__(self, root: str | Path, split: str | Mapping[str, Any] | Split | None = "all",
                 size: int | Sequence[int] = 512, channels: str = "rgbd",
                 augmentation: PaperAugmentation | None = None, seed: int = 0, max_depth_m: float = 2.0,
                 cache_dir: str | Path | None = None, limit: int | None = None, with_targets: bool = True,
                 geometric: GeometricAugmentation | None = None, depth_encoding: str = "absolute",
                 resize: str = "stretch", crop: bool = False, targets: Callable[..., dict[str, Any]] | None = None,
                 crop_size: int | None = None,
                 sample_weights: Mapping[str, Mapping[str, float]] | None = None,
                 scale: ScaleAugmentation | None = None) -> None:
        self.resize = check_resize_mode(resize)
        if resize == "short_side":
            side = short_side_of(size)
            size = (side, side)
        self.crop = bool(crop) and resize == "short_side"
        if crop_size is not None and (isinstance(crop_size, bool) or not isinstance(crop_size, int) or crop_size < 1
                                      or crop_size > short_side_of(size)):
            raise ValueError(f"data crop_size must be an int from 1 to the short side {short_side_of(size)} "
                             f"(None: the short side), got {crop_size!r}")
        self.crop_shape = (crop_size, crop_size) if crop_size is not None else size_to_shape(as_size(size))
        if scale is not None and not self.crop:
            raise ValueError("data scale (a random zoom) needs training crops (resize=short_side with crop=true): "
                             "a zoomed whole frame would change the batch's shape")
        self.scale = scale
        if channels not in CHANNEL_MODES:
            raise ValueError(f"data channels must be one of {sorted(CHANNEL_MODES)}, got {channels!r}")
        if depth_encoding not in DEPTH_ENCODINGS:
            raise ValueError(f"data depth_encoding must be one of {list(DEPTH_ENCODINGS)}, got {depth_encoding!r}")
        self.depth_encoding = depth_encoding
        self.root = Path(root)
        self.split = resolve_split(split)
        self.size = as_size(size)
        self.channels = channels
        self.augmentation = augmentation
        self.geometric = geometric
        self.seed = int(seed)
        self.max_depth_m = float(max_depth_m)
        self.with_targets = with_targets
        self.targets = targets
        self.samples: list[Sample] = filter_samples(open_dataset(self.root), self.split)
        if limit is not None:
            self.samples = self.samples[: int(limit)]
        if not self.samples:
            name = self.split.name if self.split else "all"
            raise DatasetError(self.root, f"split {name!r} selects no samples")
        if self.use_depth:
            missing = next((s.depth_path for s in self.samples if not s.depth_path.is_file()), None)
            if missing is not None:
                raise DatasetError(missing, "depth file not found (RGB-D input needs depth; use data channels=rgb "
                                            "for an RGB-only model)")
        self.sampling_weights = tag_weights(self.samples, sample_weights) if sample_weights else None
        self._original_shapes: dict[int, tuple[int, int]] = {}
        self.cache: ResizedImageCache | None = None
        if cache_dir is not None:
            self.cache = self._open_cache(Path(cache_dir))

    @functools.cached_property
    def file_stamps(self) -> list[list[tuple[int, int]]]:
        """(size, mtime in ns) of each sample's input files (RGB, and depth when used), read
        once: the cache's name and the content digest both come from them."""
        return [[file_stamp(s.rgb_path), *([file_stamp(s.depth_path)] if self.use_depth else [])]
                for s in self.samples]

    def content_digest(self) -> str:
        """A portable identity of what this dataset serves: each sample's key, labels and file
        sizes (no paths or times, so a copied dataset matches its original). A checkpoint
        records it, so that resuming a run on regenerated data is refused instead of
        silently finishing one model on two datasets."""
        digest = hashlib.sha256()
        for sample, stamps in zip(self.samples, self.file_stamps):
            sizes = [size for size, _ in stamps]
            digest.update(json.dumps([sample.key, sizes]).encode())
            digest.update(np.ascontiguousarray(sample.points, dtype=np.float64).tobytes())
        return digest.hexdigest()[:16]

    def frame_shape(self, index: int, original_shape: tuple[int, int] | None = None) -> tuple[int, int]:
        """Array shape (height, width) of sample ``index``'s whole resized frame (that of
        ``size`` under stretch). The original shape comes from the cache or the image
        header, so this never decodes pixels."""
        if self.resize == "stretch":
            return size_to_shape(self.size)
        if original_shape is None:
            original_shape = self.original_shape(index)
        return network_shape(original_shape, self.size, self.resize)

    def original_shape(self, index: int) -> tuple[int, int]:
        """Array shape (height, width) of sample ``index``'s source image, from the cache or its header."""
        if index not in self._original_shapes:
            width, height = read_image_size(self.samples[index].rgb_path)
            self._original_shapes[index] = (int(height), int(width))
        return self._original_shapes[index]

    def item_shape(self, index: int) -> tuple[int, int]:
        """Array shape (height, width) of item ``index``: the crop, or the whole frame (batch grouping)."""
        if self.crop:
            return self.crop_shape
        return size_to_shape(self.size) if self.resize == "stretch" else self.frame_shape(index)

    @property
    def use_depth(self) -> bool:
        return self.channels == "rgbd"

    @property
    def in_channels(self) -> int:
        return CHANNEL_MODES[self.channels]

    def __len__(self) -> int:
        return len(self.samples)

    # -- decoding -----------------------------------------------------------------------

    def _decode(self, index: int) -> tuple[np.ndarray, np.ndarray | None, tuple[int, int]]:
        """(rgb (h, w, 3) uint8, depth (h, w) float32 | None, original shape (height,
        width)), at the whole frame's resized shape."""
        sample = self.samples[index]
        rgb = load_rgb(sample.rgb_path)
        original = (int(rgb.shape[0]), int(rgb.shape[1]))
        self._original_shapes[index] = original
        shape = self.frame_shape(index, original)
        depth = None
        if self.use_depth:
            depth_mm = load_depth_mm(sample.depth_path)
            if depth_mm.shape != original:
                raise DatasetError(sample.depth_path, f"depth is {depth_mm.shape[1]}x{depth_mm.shape[0]} but the "
                                                      f"image is {original[1]}x{original[0]}")
            depth = prepare_depth(depth_mm, shape, self.max_depth_m, self.depth_encoding)
        return resize_rgb(rgb, shape), depth, original

    def _open_cache(self, cache_dir: Path) -> ResizedImageCache:
        keys = [s.key for s in self.samples]
        # modification times too: a cache never serves the pixels of files since rewritten
        stamps = [[value for stamp in sample_stamps for value in stamp] for sample_stamps in self.file_stamps]
        name = cache_fingerprint(self.root, keys, size_to_shape(self.size), self.use_depth, self.max_depth_m,
                                 self.depth_encoding, self.resize, stamps)
        cache = ResizedImageCache(cache_dir / name)
        # (N, 2) (height, width) rows; the file keeps its name so existing caches stay valid
        shapes_file = cache.folder / "original_sizes.npy"
        if not cache.complete:
            original_shapes = np.zeros((len(self.samples), 2), dtype=np.int64)

            def load(i: int) -> tuple[np.ndarray, np.ndarray | None]:
                rgb, depth, original = self._decode(i)
                original_shapes[i] = original
                return rgb, depth

            cache.folder.mkdir(parents=True, exist_ok=True)
            np.save(shapes_file, original_shapes)  # placeholder so the file exists before done.json
            # Frame shapes from the headers first (short_side frames differ), so the
            # files are allocated once.
            shapes = (size_to_shape(self.size) if self.resize == "stretch"
                      else [self.frame_shape(i) for i in range(len(self.samples))])
            cache.build(len(self.samples), shapes, self.use_depth, load, f"caching {self.root.name}")
            np.save(shapes_file, original_shapes)
        original_shapes = np.load(shapes_file)
        self._original_shapes = {i: (int(h), int(w)) for i, (h, w) in enumerate(original_shapes)}
        return cache

    def load_resized(self, index: int) -> tuple[np.ndarray, np.ndarray | None, tuple[int, int]]:
        if self.cache is not None:
            rgb, depth = self.cache.read(index)
            return rgb, depth, self._original_shapes[index]
        return self._decode(index)

    # -- items --------------------------------------------------------------------------

    def labels(self, index: int, original_shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
        """((N, 2) corners, (N,) angles) of a sample in pixels of its whole resized frame
        (``original_shape``: the source image's (height, width))."""
        return scale_points_corners(self.samples[index].points, original_shape,
                                    self.frame_shape(index, original_shape))

    def __getitem__(self, item: int | tuple[int, int]) -> dict[str, Any]:
        epoch, index = item if isinstance(item, tuple) else (0, item)
        rgb, depth, original = self.load_resized(index)
        corners, angles = self.labels(index, original)
        if self.scale is not None:
            rgb, depth, corners, angles = self.scale(rgb, depth, corners, angles, self.crop_shape,
                                                     sample_generator(self.seed, epoch, index, "scale"))
        frame = (int(rgb.shape[0]), int(rgb.shape[1]))
        offset = (0, 0)
        if self.crop:
            crop_shape = self.crop_shape
            offset = random_crop_offset(frame, crop_shape, sample_generator(self.seed, epoch, index, "crop"))
            (x0, y0), (crop_h, crop_w) = offset, crop_shape
            rgb = rgb[y0:y0 + crop_h, x0:x0 + crop_w]
            depth = None if depth is None else depth[y0:y0 + crop_h, x0:x0 + crop_w]
            corners, angles = crop_labels(corners, angles, offset, crop_shape)
        if self.geometric is not None:
            rgb, depth, corners, angles = self.geometric(rgb, depth, corners, angles,
                                                         sample_generator(self.seed, epoch, index, "geometric"))
        if self.augmentation is not None:
            image = torch.from_numpy(np.array(rgb, dtype=np.uint8)).permute(2, 0, 1).float().div_(255.0)
            image = self.augmentation(image, sample_generator(self.seed, epoch, index))
            network_input = to_input_tensor(image, depth)
        else:
            network_input = to_input_tensor(rgb, depth)
        item_out: dict[str, Any] = {
            "image": network_input,
            "corners": torch.from_numpy(np.array(corners, dtype=np.float32).reshape(-1, 2)),
            "angles": torch.from_numpy(np.array(angles, dtype=np.float32).reshape(-1)),
            "index": index,
            "key": self.samples[index].key,
            "original_shape": original,
            "network_shape": frame,
            "crop_offset": offset,
        }
        if self.with_targets:
            from training.targets import make_targets

            height, width = network_input.shape[-2:]
            targets = (self.targets or make_targets)(corners, angles, (int(width), int(height)))
            item_out["targets"] = {k: torch.as_tensor(v) for k, v in targets.items()}
        return item_out


def collate(items: list[dict[str, Any]]) -> dict[str, Any]:
    """Stack images and targets; keep per-image labels (variable length) as lists."""
    batch: dict[str, Any] = {
        "image": torch.stack([it["image"] for it in items]),
        "corners": [it["corners"] for it in items],
        "angles": [it["angles"] for it in items],
        "index": torch.tensor([it["index"] for it in items]),
        "key": [it["key"] for it in items],
        "original_shape": [it["original_shape"] for it in items],
        "network_shape": [it["network_shape"] for it in items],
        "crop_offset": [it["crop_offset"] for it in items],
    }
    if "targets" in items[0]:
        batch["targets"] = {k: torch.stack([it["targets"][k] for it in items]) for k in items[0]["targets"]}
    return batch


def shape_batches(dataset: TowelDataset, batch_size: int) -> list[list[int]]:
    """Indices in batches of at most ``batch_size`` whose items share one shape, in index
    order within each shape (whole short_side frames of a mixed 1:1 / 4:3 / 16:9 set
    cannot be stacked together; stretched or cropped items all form one group)."""
    groups: dict[tuple[int, int], list[int]] = {}
    for index in range(len(dataset)):
        groups.setdefault(tuple(dataset.item_shape(index)), []).append(index)
    batches = []
    for indices in groups.values():
        batches += [indices[i:i + batch_size] for i in range(0, len(indices), batch_size)]
    return sorted(batches, key=lambda batch: batch[0])
