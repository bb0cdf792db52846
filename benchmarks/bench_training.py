"""Training-pipeline benchmark: loop overhead, data throughput, end-to-end inference.

Method: every figure is the median of repeated timings after warm-up, measured in one
run so that the ratios compare like with like on a shared, noisy machine; the loop
overhead compares means of steps in a row on both sides (``step_times``).

1. Loop overhead: ``Trainer.fit`` (real loader with workers, augmentation, targets,
   AMP/scaler plumbing, scheduler, TensorBoard logging, progress bar) per step, against a
   bare forward + loss + backward + Adam step on a batch already in memory, same batch
   size and memory format. Target: at most 10 % overhead. The loader's start-up (worker
   processes and their first batch, once per run since workers persist across epochs)
   is measured apart and printed.
2. Data throughput: batches/s the DataLoader delivers alone (same workers, augmentation
   and targets) against the batches/s a bare training step consumes. Target: >= 5x.
3. End-to-end inference: ``GraspPointDetector.predict`` on a full-HD RGB-D frame
   (resize, depth normalisation, DenseRegNet, LocNet, peaks, angles, mapping back)
   against a bare DenseRegNet forward at the same network size. Target: <= 1.15x.

The training figures use the CPU demo model (MobileNetV2 at 256x256, RGB-D, batch 4) on
a generated dataset; the inference figure the paper's configuration (ConvNeXt-B,
768x768, RGB-D, 1920x1080 input) and, for reference, the CPU demo model.

    HF_HUB_OFFLINE=1 .venv/bin/python benchmarks/bench_training.py [--quick]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
import torch
from hydra.utils import instantiate
from omegaconf import OmegaConf

from dataset_contract.writer import rebuild_index, write_sample

ROOT = Path(__file__).resolve().parents[1]


def model_config(name: str, **changes) -> dict:
    config = OmegaConf.to_container(OmegaConf.load(ROOT / "conf" / "model" / f"{name}.yaml"))
    return {**config, **changes}


def make_dataset(root: Path, count: int, size: int, seed: int = 0) -> Path:
    """Images with bright quadrilaterals (towel stand-ins) and their corner labels."""
    import cv2

    rng = np.random.default_rng(seed)
    for i in range(count):
        rgb = rng.integers(0, 90, (size, size, 3), dtype=np.uint8)
        centre = rng.uniform(0.3, 0.7, 2) * size
        radius = rng.uniform(0.15, 0.3) * size
        angles = np.sort(rng.uniform(0, 2 * np.pi, 4))
        corners = centre + radius * np.column_stack([np.cos(angles), np.sin(angles)])
        cv2.fillPoly(rgb, [corners.astype(np.int32)], tuple(int(v) for v in rng.integers(150, 255, 3)))
        outward = corners - centre
        outer = corners + 20 * outward / np.linalg.norm(outward, axis=1, keepdims=True)
        depth = np.full((size, size), 800.0, np.float32) + rng.normal(0, 2, (size, size)).astype(np.float32)
        write_sample(root, f"{i:05d}", rgb, np.hstack([corners, outer]), depth_mm=depth)
    rebuild_index(root, {"name": "bench"})
    return root


def step_times(fn, repeats: int, warmup: int = 1) -> list[float]:
    """Seconds of each of ``repeats`` calls in a row. A training ratio's loop side,
    (T_N - T_1) / (N - 1), is a mean and counts every slow step, so its bare side is the
    mean of these (``statistics.fmean``). Their median would drop the machine's slow steps
    from one side only and inflate the overhead; bench_methods prints that figure too."""
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return times


def median_time(fn, repeats: int, warmup: int = 2) -> float:
    return statistics.median(step_times(fn, repeats, warmup))


def bench_training(workdir: Path, steps: int, size: int, batch: int, workers: int, rounds: int = 3
                   ) -> dict[str, float]:
    from training.data import PaperAugmentation, TowelDataset, build_loader
    from training.localization import build_localizer
    from training.losses import CeDiRNetLoss
    from training.train import Trainer, TrainingModule

    root = make_dataset(workdir / "data", count=max(64, batch * steps // 2), size=512)
    config = model_config("mobilenetv2")

    def dataset() -> TowelDataset:
        return TowelDataset(root, size=size, channels="rgbd", augmentation=PaperAugmentation(), seed=0,
                            cache_dir=workdir / "cache")

    # Bare step on an in-memory batch, in the Trainer's memory format (channels_last).
    torch.manual_seed(0)
    module = TrainingModule(instantiate(config).to(memory_format=torch.channels_last), CeDiRNetLoss())
    optimizer = torch.optim.Adam(module.parameters(), lr=1e-4)
    loader, sampler = build_loader(dataset(), batch, shuffle=True, num_workers=0)
    fixed = next(iter(loader))
    fixed["image"] = fixed["image"].contiguous(memory_format=torch.channels_last)

    def bare_step() -> None:
        optimizer.zero_grad(set_to_none=True)
        loss, _, _ = module(fixed["image"], fixed["targets"])
        loss.backward()
        optimizer.step()

    median_time(bare_step, repeats=3)  # warm-up; the figures come from the rounds below

    # The data pipeline alone.
    loader, sampler = build_loader(dataset(), batch, shuffle=True, num_workers=workers)
    sampler.set_epoch(0)
    iterator = iter(loader)
    for _ in range(min(4, len(loader) - 1)):
        next(iterator)
    timed, start = 0, time.perf_counter()
    for _ in iterator:
        timed += 1
    data_batches_per_s = timed / (time.perf_counter() - start)

    # The full loop: Trainer.fit for `steps` steps (after a warm-up segment).
    def trainer(run_dir: Path, max_steps: int) -> Trainer:
        torch.manual_seed(0)
        return Trainer(model=instantiate(config), loss=CeDiRNetLoss(), model_config=config, train_set=dataset(),
                       val_set=None, make_optimizer=lambda params: torch.optim.Adam(params, lr=1e-4),
                       make_scheduler=lambda optimizer, total_iters: torch.optim.lr_scheduler.PolynomialLR(
                           optimizer, total_iters=total_iters, power=0.9),
                       run_dir=run_dir, localizer=build_localizer(kind="locnet"), epochs=1000, batch_size=batch,
                       num_workers=workers, device="cpu", max_steps=max_steps, checkpoint_every_steps=0,
                       log_every_steps=20, image_log_every_steps=0, progress=True)

    # Alternate bare and loop segments (the machine is shared: interleaving makes the
    # ratio robust to load that changes over the run). Each fit() starts DataLoader workers
    # and waits for their first batch, a once-per-run cost; a 1-step and an N-step segment
    # per round separate it from the per-step cost: step = (T_N - T_1) / (N - 1).
    warm = trainer(workdir / "run", max_steps=3)
    warm.fit()
    done, bare_times, loop_times, startups = 3, [], [], []

    def timed_segment(count: int) -> float:
        nonlocal done
        segment = trainer(workdir / "run", max_steps=done + count)  # resumes where the last one stopped
        start = time.perf_counter()
        segment.fit()
        done += count
        return time.perf_counter() - start - _save_cost(segment)

    for _ in range(rounds):
        bare_times.append(statistics.fmean(step_times(bare_step, repeats=steps)))
        one, many = timed_segment(1), timed_segment(steps)
        loop_times.append((many - one) / (steps - 1))
        startups.append(one - loop_times[-1])
    return {"bare_step_s": statistics.median(bare_times), "loop_step_s": statistics.median(loop_times),
            "startup_s": statistics.median(startups), "data_batches_per_s": data_batches_per_s,
            "consumed_batches_per_s": 1.0 / statistics.median(bare_times)}


def _save_cost(trainer) -> float:
    """Time of the end-of-run checkpoint write, excluded from the per-step loop time (it
    happens once per run, or every checkpoint_every_steps, not per step)."""
    start = time.perf_counter()
    trainer.save()
    return time.perf_counter() - start


def bench_inference(model_name: str, size: int, repeats: int) -> dict[str, float]:
    from training.inference import GraspPointDetector
    from training.localization import build_localizer

    torch.manual_seed(0)
    model = instantiate(model_config(model_name, pretrained=False)).eval()
    detector = GraspPointDetector(model, build_localizer(kind="locnet"), size=size, channels="rgbd", threshold=0.1)
    rng = np.random.default_rng(0)
    rgb = rng.integers(0, 255, (1080, 1920, 3), dtype=np.uint8)
    depth = rng.uniform(600, 1200, (1080, 1920)).astype(np.float32)
    x = detector.preprocess(rgb, depth).contiguous(memory_format=torch.channels_last)  # the detector's layout
    with torch.no_grad():
        bare = median_time(lambda: model(x), repeats=repeats, warmup=1)
        full = median_time(lambda: detector.predict(rgb, depth), repeats=repeats, warmup=1)
    return {"bare_forward_s": bare, "end_to_end_s": full}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats (smoke run)")
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--threads", type=int, default=None, help="torch threads (default: torch's choice)")
    parser.add_argument("--skip-paper-inference", action="store_true")
    args = parser.parse_args()
    steps = 8 if args.quick else 20
    if args.threads:
        torch.set_num_threads(args.threads)
    with tempfile.TemporaryDirectory() as tmp:
        t = bench_training(Path(tmp), steps=steps, size=256, batch=4, workers=args.workers)
    overhead = t["loop_step_s"] / t["bare_step_s"] - 1
    data_ratio = t["data_batches_per_s"] / t["consumed_batches_per_s"]
    print(f"threads={torch.get_num_threads()} workers={args.workers} (MobileNetV2 RGB-D 256x256, batch 4)")
    print(f"bare train step        {1000 * t['bare_step_s']:8.1f} ms")
    print(f"Trainer loop step      {1000 * t['loop_step_s']:8.1f} ms   overhead {100 * overhead:+.1f} % "
          f"(target <= 10 %)")
    print(f"loader start-up        {1000 * t['startup_s']:8.1f} ms once per fit() (workers persist across epochs; "
          f"the first batch waits for them)")
    print(f"data pipeline          {t['data_batches_per_s']:8.2f} batches/s vs {t['consumed_batches_per_s']:.2f} "
          f"consumed -> {data_ratio:.1f}x (target >= 5x)")
    cases = [("mobilenetv2", 256)] + ([] if args.skip_paper_inference else [("convnext_base", 768)])
    for name, size in cases:
        r = bench_inference(name, size, repeats=3 if args.quick else 5)
        ratio = r["end_to_end_s"] / r["bare_forward_s"]
        print(f"inference {name:>13s} {size}x{size} from 1920x1080 RGB-D: bare forward "
              f"{1000 * r['bare_forward_s']:.1f} ms, end-to-end {1000 * r['end_to_end_s']:.1f} ms -> "
              f"{ratio:.3f}x (target <= 1.15x)")


if __name__ == "__main__":
    main()
