"""DenseRegNet heads benchmark: the low-resolution form of "bilinear x4, then a 3x3
convolution" (training/models/upsampled_conv.py) against the plain layers it replaces.

Why: the full-resolution 3x3 convolution down to 2-3 output channels, and the 32-channel
upsampled map it reads, were the slowest part of a CPU training step; the phase form computes
the same function at stride 4. This prints what it buys for the CPU demo model's training
step and forward on the machine at hand.

Method: one model (MobileNetV2, RGB, 256x256, batch 4, channels_last, the CeDiRNet loss),
one batch in memory, both heads switched between the plain layers and their own
``DenseHead.forward`` on the same instances; rounds interleave the forms and each side's
figure is the median of the rounds' mean step times, so both sides see the same machine.

    HF_HUB_OFFLINE=1 .venv/bin/python benchmarks/bench_heads.py [--quick]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import types
from pathlib import Path

import torch
from hydra.utils import instantiate

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_training import make_dataset, model_config, step_times  # noqa: E402


def plain_forward(head: torch.nn.Sequential, x: torch.Tensor) -> torch.Tensor:
    """The head as its modules describe it: the upsampled map is built at full resolution."""
    for module in head:
        x = module(x)
    return x


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer rounds (smoke run)")
    args = parser.parse_args()
    rounds, repeats = (2, 3) if args.quick else (6, 5)
    from training.data import PaperAugmentation, TowelDataset, build_loader
    from training.losses import CeDiRNetLoss
    from training.train import TrainingModule

    with tempfile.TemporaryDirectory() as tmp:
        root = make_dataset(Path(tmp) / "data", count=8, size=512)
        dataset = TowelDataset(root, size=256, channels="rgb", augmentation=PaperAugmentation(), seed=0)
        batch = next(iter(build_loader(dataset, 4, shuffle=False, num_workers=0)[0]))
    torch.manual_seed(0)
    model = instantiate(model_config("mobilenetv2", in_channels=3, pretrained=False))
    module = TrainingModule(model.to(memory_format=torch.channels_last), CeDiRNetLoss(hard_background_gamma=2.0))
    optimizer = torch.optim.Adam(module.parameters(), lr=1e-4)
    image = batch["image"].contiguous(memory_format=torch.channels_last)
    heads = [model.direction_head, model.orientation_head]

    def train_step() -> None:
        optimizer.zero_grad(set_to_none=True)
        loss, _, _ = module(image, batch["targets"])
        loss.backward()
        optimizer.step()

    def forward() -> None:
        with torch.no_grad():
            model.eval()
            model(image)
            model.train()

    figures: dict[str, list[float]] = {f"{form} {what}": [] for form in ("plain", "phase")
                                       for what in ("step", "forward")}
    for _ in range(rounds):
        for form in ("plain", "phase"):
            for head in heads:
                if form == "plain":
                    head.forward = types.MethodType(plain_forward, head)
                else:  # DenseHead.forward itself, the code a training step runs
                    vars(head).pop("forward", None)
            figures[f"{form} step"].append(statistics.fmean(step_times(train_step, repeats)))
            figures[f"{form} forward"].append(statistics.fmean(step_times(forward, repeats)))
    median = {name: statistics.median(values) for name, values in figures.items()}
    print(f"threads={torch.get_num_threads()} (MobileNetV2 RGB 256x256, batch 4, channels_last)")
    for what in ("step", "forward"):
        plain, phase = median[f"plain {what}"], median[f"phase {what}"]
        print(f"{'training step' if what == 'step' else 'forward':13s} plain {1000 * plain:7.1f} ms   "
              f"phase {1000 * phase:7.1f} ms   -> {plain / phase:.3f}x faster")


if __name__ == "__main__":
    main()
