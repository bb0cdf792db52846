"""Mixed-precision benchmark: the CPU demo recipe's training step under ``trainer.amp=off``
against ``trainer.amp=native`` (bf16 autocast where the CPU has bf16 units, off elsewhere)
and, for reference, forced ``bf16``.

Why: CPU bf16 autocast pays off only on CPUs that multiply bf16 natively (AVX512-BF16,
AMX); elsewhere it is emulated and slower. ``native`` is what the demo, make compare and the
shipped detectors' build use, so this prints what it buys on the machine at hand, and whether it
resolved to bf16.

Method: ``Trainer.fit`` of the CeDiRNet CPU demo recipe (MobileNetV2, 256x256 crops,
batch 4, one loader worker, the real loader, augmentation, targets and loss) on a
generated dataset, every sample cached by a warm-up run first so no side pays for
decoding. Rounds interleave the modes; each round's step time is (T_N - T_1) / (N - 1)
(the loader's start-up cancels), and the speed-up is the median of the rounds' ratios.

    HF_HUB_OFFLINE=1 .venv/bin/python benchmarks/bench_precision.py [--quick] [--threads 2]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_methods import build_trainer, compose_method  # noqa: E402
from bench_training import _save_cost, make_dataset  # noqa: E402

MODES = ("off", "native", "bf16")


def step_seconds(root: Path, run_dir: Path, amp: str, steps: int, batch: int, workers: int) -> float:
    """One round's training-step time for ``amp``: (T_steps - T_1) / (steps - 1)."""
    cfg = compose_method("cedirnet", "rgb", root, run_dir, 256, extra=(f"trainer.amp={amp}",))
    times = []
    for count in (1, steps):
        trainer = build_trainer(cfg, run_dir / str(count), count, workers, batch)
        trainer.progress = False
        start = time.perf_counter()
        trainer.fit()
        times.append(time.perf_counter() - start - _save_cost(trainer))
    return (times[1] - times[0]) / (steps - 1)


def main() -> None:
    from training.train import AmpSettings, cpu_has_bf16_units

    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer steps and rounds (smoke run)")
    parser.add_argument("--threads", type=int, default=2, help="torch threads (the demo's and compare's: 2)")
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--batch", type=int, default=4)
    args = parser.parse_args()
    steps, rounds = (6, 2) if args.quick else (30, 3)
    torch.set_num_threads(args.threads)
    torch.set_flush_denormal(True)
    native = AmpSettings.resolve("native", torch.device("cpu"))
    print(f"threads={args.threads} batch={args.batch} steps/round={steps} rounds={rounds}; CPU bf16 units: "
          f"{cpu_has_bf16_units()} -> amp=native is {'bf16' if native.enabled else 'fp32'}")
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        root = make_dataset(work / "data", count=args.batch * (steps + 2), size=512)
        step_seconds(root, work / "warm", "off", steps + 1, args.batch, args.workers)  # fills the sample cache
        times: dict[str, list[float]] = {mode: [] for mode in MODES}
        for r in range(rounds):
            for mode in MODES:
                times[mode].append(step_seconds(root, work / f"{mode}{r}", mode, steps, args.batch, args.workers))
    print("\n| trainer.amp | training step (ms) | speed-up over off (median of rounds) |")
    print("|---|---:|---:|")
    for mode in MODES:
        ratio = statistics.median(off / t for off, t in zip(times["off"], times[mode]))
        print(f"| {mode} | {1000 * statistics.median(times[mode]):.0f} | {ratio:.2f}x |")


if __name__ == "__main__":
    main()
