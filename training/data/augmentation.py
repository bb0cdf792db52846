"""The paper's photometric augmentation, random per sample and reproducible from a seed.

Each sample of each epoch gets its own generator, seeded from (seed, epoch, index). The
reference implementation re-seeded one generator to the same value before every sample,
so every image got the same "random" jitter; here two samples (or two epochs of the
same sample) get independent draws, yet a rerun with the same seed reproduces them all,
whichever DataLoader worker happens to load a sample.

Only photometric changes are applied (blur, colour jitter), so the labels and the
targets computed from them are unchanged.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Sequence

import numpy as np
import torch
from torchvision.transforms.v2 import functional as F

from dataset_contract.angles import scale_angles
from training.data.transforms import points_to_network, resize_depth, resize_rgb


def sample_generator(seed: int, epoch: int, index: int, stream: str = "photometric") -> torch.Generator:
    """A torch generator that is a pure function of (seed, epoch, index, stream).

    The numbers are hashed (not added), so nearby triples give unrelated streams; each
    augmentation has its own ``stream`` so enabling one never changes another's draws."""
    digest = hashlib.blake2b(f"{seed}/{epoch}/{index}/{stream}".encode(), digest_size=8).digest()
    generator = torch.Generator()
    generator.manual_seed(int.from_bytes(digest, "little") & ((1 << 63) - 1))
    return generator


#: RGB -> YIQ (NTSC). Hue is the angle of the (I, Q) chroma vector, so a hue shift is a
#: rotation in that plane: one 3x3 matrix on the image, ~10x cheaper than an HSV round trip.
_RGB_TO_YIQ = torch.tensor([[0.299, 0.587, 0.114], [0.596, -0.274, -0.322], [0.211, -0.523, 0.312]],
                           dtype=torch.float64)


def rotate_hue(image: torch.Tensor, shift: float) -> torch.Tensor:
    """(3, H, W) RGB in [0, 1], hue turned by ``shift`` turns (shift in [-0.5, 0.5])."""
    angle = 2.0 * math.pi * shift
    cos, sin = math.cos(angle), math.sin(angle)
    rotation = torch.tensor([[1.0, 0.0, 0.0], [0.0, cos, -sin], [0.0, sin, cos]], dtype=torch.float64)
    matrix = (torch.linalg.inv(_RGB_TO_YIQ) @ rotation @ _RGB_TO_YIQ).to(image.dtype)
    return torch.einsum("ij,jhw->ihw", matrix, image)


def gaussian_blur(image: torch.Tensor, sigma: float) -> torch.Tensor:
    """Gaussian blur of (3, H, W), radius ceil(3 sigma), reflected borders (OpenCV's
    separable filter: ~10x faster on CPU than a depthwise torch convolution)."""
    import cv2

    radius = max(1, int(math.ceil(3.0 * sigma)))
    pixels = np.ascontiguousarray(image.permute(1, 2, 0).numpy(), dtype=np.float32)
    blurred = cv2.GaussianBlur(pixels, (2 * radius + 1, 2 * radius + 1), sigmaX=sigma, sigmaY=sigma,
                               borderType=cv2.BORDER_REFLECT_101)
    return torch.from_numpy(blurred.reshape(pixels.shape)).permute(2, 0, 1).to(image.dtype)


def _uniform(generator: torch.Generator, low: float, high: float) -> float:
    return float(low + (high - low) * torch.rand((), generator=generator))


class PaperAugmentation:
    """Gaussian blur (sigma in ``blur_sigma``) and colour jitter, each with probability p.

    Colour jitter draws brightness, contrast and saturation factors in 1 +/- the given
    amounts and a hue shift in +/- ``hue`` (fraction of a turn), applied in a random
    order, like torchvision's ColorJitter but with every draw taken from the given
    generator. Hue turns as a rotation of the YIQ chroma plane and the blur is separable:
    both are ~10x cheaper than torchvision's HSV round trip and dense 2-D kernel, which
    keeps the data workers off the training step's cores.
    """

    def __init__(self, blur_probability: float = 0.5, blur_sigma: tuple[float, float] = (0.5, 2.0),
                 jitter_probability: float = 0.5, brightness: float = 0.3, contrast: float = 0.3,
                 saturation: float = 0.3, hue: float = 0.3) -> None:
        if not 0.0 <= hue <= 0.5:
            raise ValueError(f"hue must be in [0, 0.5] (a fraction of a colour-wheel turn), got {hue}")
        self.blur_probability = float(blur_probability)
        self.blur_sigma = (float(blur_sigma[0]), float(blur_sigma[1]))
        self.jitter_probability = float(jitter_probability)
        self.brightness = float(brightness)
        self.contrast = float(contrast)
        self.saturation = float(saturation)
        self.hue = float(hue)

    def draw(self, generator: torch.Generator) -> dict[str, float | list[int] | None]:
        """The random parameters for one sample (also what tests inspect)."""
        params: dict[str, float | list[int] | None] = {"blur_sigma": None, "jitter_order": None}
        if float(torch.rand((), generator=generator)) < self.blur_probability:
            params["blur_sigma"] = _uniform(generator, *self.blur_sigma)
        if float(torch.rand((), generator=generator)) < self.jitter_probability:
            params["jitter_order"] = torch.randperm(4, generator=generator).tolist()
            params["brightness"] = _uniform(generator, 1 - self.brightness, 1 + self.brightness)
            params["contrast"] = _uniform(generator, 1 - self.contrast, 1 + self.contrast)
            params["saturation"] = _uniform(generator, 1 - self.saturation, 1 + self.saturation)
            params["hue"] = _uniform(generator, -self.hue, self.hue)
        return params

    def apply(self, image: torch.Tensor, params: dict) -> torch.Tensor:
        """(3, H, W) float RGB in [0, 1] -> augmented image, same shape and range."""
        if params.get("blur_sigma") is not None:
            image = gaussian_blur(image, float(params["blur_sigma"]))
        for op in params.get("jitter_order") or []:
            if op == 0:
                image = F.adjust_brightness(image, params["brightness"])
            elif op == 1:
                image = F.adjust_contrast(image, params["contrast"])
            elif op == 2:
                image = F.adjust_saturation(image, params["saturation"])
            else:
                image = rotate_hue(image, params["hue"]).clamp_(0.0, 1.0)
        return image.clamp_(0.0, 1.0)

    def __call__(self, image: torch.Tensor, generator: torch.Generator) -> torch.Tensor:
        return self.apply(image, self.draw(generator))


class GeometricAugmentation:
    """Optional flips and (for square inputs) transposition, labels transformed with them.

    Not in the paper (which used photometric augmentation only); useful when a small
    synthetic set has to generalise (the CPU demo). Corners are (x, y) network pixels with
    pixel centres at integers; the approach direction (sin theta, cos theta) = (dx, dy)
    is flipped/swapped like any vector, so angles stay consistent with the image.
    """

    def __init__(self, horizontal_flip: float = 0.5, vertical_flip: float = 0.5, transpose: float = 0.5) -> None:
        self.horizontal_flip = float(horizontal_flip)
        self.vertical_flip = float(vertical_flip)
        self.transpose = float(transpose)

    def draw(self, generator: torch.Generator) -> dict[str, bool]:
        u = torch.rand(3, generator=generator).tolist()
        return {"hflip": u[0] < self.horizontal_flip, "vflip": u[1] < self.vertical_flip,
                "transpose": u[2] < self.transpose}

    def apply(self, rgb, depth, corners, angles, params: dict[str, bool]):
        """rgb (H, W, 3), depth (H, W) or None, corners (N, 2), angles (N,) -> transformed copies."""


        height, width = rgb.shape[:2]
        corners = np.array(corners, dtype=np.float64).reshape(-1, 2)
        dx, dy = np.sin(angles), np.cos(angles)
        if params["hflip"]:
            rgb, depth = rgb[:, ::-1], None if depth is None else depth[:, ::-1]
            corners[:, 0] = width - 1 - corners[:, 0]
            dx = -dx
        if params["vflip"]:
            rgb, depth = rgb[::-1], None if depth is None else depth[::-1]
            corners[:, 1] = height - 1 - corners[:, 1]
            dy = -dy
        if params["transpose"] and height == width:
            rgb, depth = rgb.transpose(1, 0, 2), None if depth is None else depth.T
            corners = corners[:, ::-1].copy()   # a copy: an empty (0, 2) view keeps its negative stride
            dx, dy = dy, dx
        contiguous = None if depth is None else np.ascontiguousarray(depth)
        return np.ascontiguousarray(rgb), contiguous, np.ascontiguousarray(corners), np.arctan2(dx, dy)

    def __call__(self, rgb, depth, corners, angles, generator: torch.Generator):
        return self.apply(rgb, depth, corners, angles, self.draw(generator))


class ScaleAugmentation:
    """A random zoom of the whole frame before the training crop, labels moved with it.

    Not in the paper. simgen's towels span 8-70 % of the frame width, but a synthetic set of
    a few hundred towels holds each towel at only the few scales its views happened to give,
    and the CPU demo's detector misses most on small towels in wide frames. Zooming the
    cached frame by a log-uniform factor adds scales for free, without simulating more
    towels. A frame zoomed out below the crop is placed at a random spot on a neutral
    canvas (the ImageNet mean colour, which the network sees as zero, and the frame's
    median depth), so the crop still has its size; the canvas holds no corners.
    """

    #: ImageNet's mean colour in uint8: zero after the network's input normalisation.
    MEAN_RGB = (124, 116, 104)

    def __init__(self, scale_range: Sequence[float] = (0.7, 1.4), probability: float = 1.0) -> None:
        low, high = (float(v) for v in scale_range)
        if not 0.0 < low <= high:
            raise ValueError(f"ScaleAugmentation scale_range must be 0 < low <= high, got {list(scale_range)}")
        if not 0.0 <= float(probability) <= 1.0:
            raise ValueError(f"ScaleAugmentation probability must be in [0, 1], got {probability!r}")
        self.scale_range = (low, high)
        self.probability = float(probability)

    def draw(self, generator: torch.Generator) -> dict[str, float]:
        u = torch.rand(4, generator=generator).tolist()
        low, high = self.scale_range
        scale = math.exp(math.log(low) + u[1] * (math.log(high) - math.log(low))) if u[0] < self.probability else 1.0
        return {"scale": scale, "place_x": u[2], "place_y": u[3]}

    def apply(self, rgb: np.ndarray, depth: np.ndarray | None, corners: np.ndarray, angles: np.ndarray,
              params: dict[str, float], min_shape: tuple[int, int]):
        """rgb (H, W, 3) uint8, depth (H, W) or None, corners (N, 2), angles (N,) -> the
        zoomed frame, at least ``min_shape`` = (h, w) (the crop), and its labels."""
        height, width = rgb.shape[:2]
        corners = np.array(corners, dtype=np.float64).reshape(-1, 2)
        angles = np.asarray(angles, dtype=np.float64).reshape(-1)
        if params["scale"] != 1.0:
            shape = (max(1, round(height * params["scale"])), max(1, round(width * params["scale"])))
            rgb, depth = resize_rgb(rgb, shape), None if depth is None else resize_depth(depth, shape)
            corners = points_to_network(corners, (height, width), shape)   # the resize's pixel-centre rule
            angles = scale_angles(angles, shape[1] / width, shape[0] / height)
            height, width = shape
        canvas_h, canvas_w = max(height, min_shape[0]), max(width, min_shape[1])
        if (canvas_h, canvas_w) != (height, width):
            x0 = int(params["place_x"] * (canvas_w - width + 1 - 1e-9))
            y0 = int(params["place_y"] * (canvas_h - height + 1 - 1e-9))
            canvas = np.empty((canvas_h, canvas_w, 3), dtype=np.uint8)
            canvas[:] = self.MEAN_RGB
            canvas[y0:y0 + height, x0:x0 + width] = rgb
            rgb = canvas
            if depth is not None:
                depth_canvas = np.full((canvas_h, canvas_w), float(np.median(depth)), dtype=np.float32)
                depth_canvas[y0:y0 + height, x0:x0 + width] = depth
                depth = depth_canvas
            corners = corners + np.array([x0, y0], dtype=np.float64)
        return rgb, depth, corners, angles

    def __call__(self, rgb, depth, corners, angles, min_shape: tuple[int, int], generator: torch.Generator):
        return self.apply(rgb, depth, corners, angles, self.draw(generator), min_shape)
