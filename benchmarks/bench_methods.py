"""Per-method speed benchmark: the shared trainer's and the deployed detector's overhead
over the bare network, for every method (cedirnet, heatmap, centernet, faster_rcnn).

Method: every figure is a median of repeated timings after warm-up, the two sides of each
ratio measured interleaved in one run, so the ratios compare like with like on a shared,
noisy machine. Each method uses its CPU-scale config (MobileNetV2; ``--channels``, RGB by
default as in ``make compare``) under the CPU demo's recipe (``experiment=cpu_demo``:
256x256 random crops of short-side frames, the paper's augmentation + flips, batch 4).

(a) Training-step overhead: ``Trainer.fit`` per step (the loader reading a cached
    dataset, augmentation, the method's targets, loss, backward, optimiser, scheduler,
    TensorBoard scalars every ``log_every_steps``, progress bar) against a bare
    forward + loss + backward + optimiser step of the same model on one batch already in
    memory (same batch size, memory format and method code). The loader's start-up, once
    per ``fit()``, is separated out as in bench_training.py: step = (T_N - T_1) / (N - 1).
    The bare side is the mean of ``--steps`` steps in a row, since that difference is a
    mean too (until 25 Dec it was their median, which left the machine's slow steps out of
    one side only; the figure that estimator gives is printed beside). Each round times the
    bare steps and then the loop; the figure is the median of the rounds' ratios, printed
    with their range (this machine's speed drifts 10-15 % between rounds, which a ratio of
    medians over all rounds would mix in). Target: <= 1.10.
(b) Inference from a full-HD frame: ``GraspPointDetector.predict`` on a 1920x1080 RGB
    (+ depth for RGB-D) frame (resize, normalisation, forward, decoding, mapping back)
    against the bare forward of the same network on the already prepared input at the
    method's resolution (455x256 for short side 256), each repetition timing the sides
    back to back; the figure is the median of the repetitions' ratios. Target: <= 1.15. For CeDiRNet the
    network is DenseRegNet + LocNet (one ONNX graph); the ratio against that graph is
    printed as well, since LocNet is a learned part of the model rather than decoding. The
    ``cedirnet_lite`` row is CeDiRNet with the lite LocNet (``localizer=locnet_lite``).
    CeDiRNet's detector runs DenseRegNet with its BatchNorms folded; its bare forward is
    that same folded network, and the fold's gain over the network as trained is printed
    on its own line.

    HF_HUB_OFFLINE=1 .venv/bin/python benchmarks/bench_methods.py [--quick] [--methods heatmap,centernet]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_training import _save_cost, make_dataset, median_time, step_times  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
METHODS = ("cedirnet", "cedirnet_lite", "heatmap", "centernet", "faster_rcnn")
#: rows that are a method with other config groups; a localizer only decodes, so such a row
#: has no training-step figure of its own (the step never runs the localizer)
VARIANTS = {"cedirnet_lite": ("cedirnet", ("localizer=locnet_lite",))}
MODELS = {"cedirnet": "mobilenetv2", "heatmap": "heatmap_mobilenetv2", "centernet": "centernet_mobilenetv2",
          "faster_rcnn": "faster_rcnn_mobilenetv2", "detr": "detr_mobilenetv2",  # --methods detr,deformable_detr
          "deformable_detr": "deformable_detr_mobilenetv2"}  # (transformers, the "detr" extra)


def compose_method(method: str, channels: str, root: Path, run_dir: Path, size: int, extra: tuple[str, ...] = ()):
    """The method's training config as ``make compare`` builds it (random init: timing only)."""
    from hydra import compose, initialize_config_dir

    method, variant = VARIANTS.get(method, (method, ()))
    extra = (*variant, *extra)
    channels = "rgb" if method in ("faster_rcnn", "detr", "deformable_detr") else channels
    overrides = ["experiment=cpu_demo", f"method={method}", f"model={MODELS[method]}", "model.pretrained=false",
                 f"model.in_channels={3 if channels == 'rgb' else 4}", f"data.channels={channels}",
                 f"data.size={size}", f"synthetic_root={root}", f"run_dir={run_dir}",
                 f"data.train.cache_dir={run_dir.parent / 'cache'}", *extra]
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        return compose(config_name="train", overrides=overrides)


def build_trainer(cfg, run_dir: Path, max_steps: int, workers: int, batch: int):
    from hydra.utils import instantiate
    from omegaconf import OmegaConf

    from training.train import Trainer

    torch.manual_seed(0)
    method = instantiate(cfg.method)
    trainer_args = {**OmegaConf.to_container(cfg.trainer, resolve=True), "max_steps": max_steps,
                    "max_minutes": None, "epochs": 1000, "num_workers": workers, "batch_size": batch,
                    "device": "cpu", "checkpoint_every_steps": 0, "image_log_every_steps": 0, "progress": True}
    return Trainer(model=instantiate(cfg.model), loss=instantiate(cfg.loss),
                   model_config=OmegaConf.to_container(cfg.model, resolve=True),
                   train_set=instantiate(cfg.data.train, targets=method.target_builder()), val_set=None,
                   make_optimizer=instantiate(cfg.optim.optimizer, _partial_=True),
                   make_scheduler=instantiate(cfg.optim.scheduler, _partial_=True), method=method, evaluator=None,
                   run_dir=run_dir, config=OmegaConf.to_container(cfg, resolve=True), **trainer_args)


def bench_training(method: str, root: Path, workdir: Path, steps: int, rounds: int, size: int, batch: int,
                   workers: int, channels: str) -> dict[str, float]:
    from hydra.utils import instantiate

    from training.data import build_loader
    from training.train import TrainingModule

    run_dir = workdir / f"run_{method}"
    cfg = compose_method(method, channels, root, run_dir, size)

    # The bare step: the same model, loss and method code on one batch already in memory.
    torch.manual_seed(0)
    method_obj = instantiate(cfg.method)
    module = TrainingModule(instantiate(cfg.model).to(memory_format=torch.channels_last), instantiate(cfg.loss),
                            method_obj)
    module.train()
    optimizer = instantiate(cfg.optim.optimizer, _partial_=True)(params=list(module.parameters()))
    dataset = instantiate(cfg.data.train, targets=method_obj.target_builder())
    loader, sampler = build_loader(dataset, batch, shuffle=True, num_workers=0)
    sampler.set_epoch(0)
    fixed = next(iter(loader))
    image = fixed["image"].contiguous(memory_format=torch.channels_last)

    def bare_step() -> None:
        optimizer.zero_grad(set_to_none=True)
        loss, _, _ = module(image, fixed["targets"], fixed["corners"], fixed["angles"])
        loss.backward()
        optimizer.step()

    median_time(bare_step, repeats=2)  # warm-up

    warm = build_trainer(cfg, run_dir, 2, workers, batch)
    warm.fit()
    done, bare_times, bare_medians, loop_times, startups = 2, [], [], [], []

    def timed_segment(count: int) -> float:
        nonlocal done
        segment = build_trainer(cfg, run_dir, done + count, workers, batch)  # resumes where the last stopped
        start = time.perf_counter()
        segment.fit()
        done += count
        return time.perf_counter() - start - _save_cost(segment)

    for _ in range(rounds):  # interleaved: bare, loop, bare, loop, ...
        times = step_times(bare_step, repeats=steps)
        bare_times.append(statistics.fmean(times))  # a mean, as the loop's (T_N - T_1) / (N - 1)
        bare_medians.append(statistics.median(times))
        one, many = timed_segment(1), timed_segment(steps)
        loop_times.append((many - one) / (steps - 1))
        startups.append(one - loop_times[-1])
    # each round's ratio from its own adjacent timings: the machine's speed drifts by 10-15 %
    # between rounds, so a ratio of medians taken over all rounds mixes two speeds
    ratios = [loop / bare for loop, bare in zip(loop_times, bare_times)]
    return {"bare_step_s": statistics.median(bare_times), "loop_step_s": statistics.median(loop_times),
            "startup_s": statistics.median(startups), "ratio": statistics.median(ratios),
            "ratio_range": (min(ratios), max(ratios)),
            "ratio_over_median_bare": statistics.median(loop / bare for loop, bare in zip(loop_times, bare_medians))}


def bench_inference(method: str, workdir: Path, repeats: int, size: int, channels: str,
                    frame: tuple[int, int] = (1080, 1920)) -> dict[str, float]:
    from hydra.utils import instantiate

    from training.data.transforms import pad_to_multiple
    from training.inference import GraspPointDetector

    cfg = compose_method(method, channels, workdir / "unused", workdir / f"inf_{method}", size)
    torch.manual_seed(0)
    model = instantiate(cfg.model).eval()
    method_obj = instantiate(cfg.method)
    # CeDiRNet as GraspPointDetector.from_checkpoint builds it: from its localizer module, which the
    # detector folds (training.models.batchnorm_folding); a baseline through its method.
    localizer = getattr(method_obj, "localizer", None)
    detector = GraspPointDetector(model, localizer, size=size, channels=str(cfg.data.channels), threshold=0.3,
                                  resize=str(cfg.data.resize), depth_encoding="absolute",
                                  peak_options=getattr(method_obj, "peak_options", None) or None,
                                  method=None if localizer is not None else method_obj)
    rng = np.random.default_rng(0)
    rgb = rng.integers(0, 255, (*frame, 3), dtype=np.uint8)
    depth = rng.uniform(600, 1200, frame).astype(np.float32) if detector.channels == "rgbd" else None
    # The bare forward: the network alone on the prepared input at the method's resolution
    # (padded to the network stride, in the detector's channels_last layout).
    # Faster R-CNN: its own input, the frame padded by half a box (torchvision's transform,
    # RPN, box head and NMS are all inside the model).
    # CeDiRNet's detector runs DenseRegNet with its BatchNorms folded (training.models.batchnorm_folding):
    # the bare forward is that network, so the ratio is the pipeline's overhead alone; the fold's own
    # gain is printed against the network as trained.
    prepared = detector.preprocess(rgb, depth)
    x = pad_to_multiple(prepared).contiguous(memory_format=torch.channels_last)
    network = detector.model   # CeDiRNet: the folded copy; a baseline: the model itself
    bare_fn = (lambda: network(method_obj._padded(prepared))) if method == "faster_rcnn" else (lambda: network(x))
    full_fn = lambda: detector.predict(rgb, depth)  # noqa: E731
    # CeDiRNet's network is two: DenseRegNet and LocNet, exported together as one ONNX graph
    # (training.export_onnx, from the detector's own localizer); its second ratio is against
    # that graph's forward.
    def network_graph() -> torch.Tensor:
        return detector.localizer(network(x)["direction"].float())

    graph_fn = network_graph if localizer is not None else None
    folded = network is not model
    timed = ([(bare_fn, []), (full_fn, [])] + ([(graph_fn, [])] if graph_fn is not None else [])
             + ([(lambda: model(x), [])] if folded else []))
    with torch.no_grad():
        for fn, _ in timed * 2:  # warm-up
            fn()
        for _ in range(repeats):  # interleaved repetitions
            for fn, times in timed:
                start = time.perf_counter()
                fn()
                times.append(time.perf_counter() - start)
    # Each repetition's ratio from its own adjacent timings, then the median (as the training
    # rounds): the machine's speed drifts, and a ratio of medians would mix two speeds.
    full = timed[1][1]
    result = {"bare_forward_s": statistics.median(timed[0][1]), "end_to_end_s": statistics.median(full),
              "network_shape": tuple(x.shape[-2:]),
              "ratio": statistics.median(f / b for f, b in zip(full, timed[0][1]))}
    if graph_fn is not None:
        result["graph_forward_s"] = statistics.median(timed[2][1])
        result["ratio_graph"] = statistics.median(f / g for f, g in zip(full, timed[2][1]))
    if folded:
        result["trained_forward_s"] = statistics.median(timed[-1][1])
        result["ratio_folded"] = statistics.median(b / t for b, t in zip(timed[0][1], timed[-1][1]))
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer steps and repeats (smoke run)")
    parser.add_argument("--methods", default=",".join(METHODS))
    parser.add_argument("--channels", default="rgb", choices=("rgb", "rgbd"))
    parser.add_argument("--size", type=int, default=256, help="data.size (short side)")
    parser.add_argument("--batch", type=int, default=4)
    parser.add_argument("--workers", type=int, default=1, help="loader workers (the demo's and compare's: 1)")
    parser.add_argument("--threads", type=int, default=2, help="torch threads (the demo's and compare's: 2)")
    parser.add_argument("--steps", type=int, default=None, help="steps per timed loop segment")
    parser.add_argument("--rounds", type=int, default=None)
    parser.add_argument("--repeats", type=int, default=None, help="inference repetitions")
    parser.add_argument("--skip-training", action="store_true")
    parser.add_argument("--skip-inference", action="store_true")
    args = parser.parse_args()
    steps = args.steps or (4 if args.quick else 12)
    rounds = args.rounds or (2 if args.quick else 3)
    repeats = args.repeats or (5 if args.quick else 15)
    torch.set_num_threads(args.threads)
    torch.set_flush_denormal(True)  # what the Trainer does on a CPU (trainer.flush_denormal), for both sides
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    print(f"threads={torch.get_num_threads()} workers={args.workers} batch={args.batch} size={args.size} "
          f"channels={args.channels} (Faster R-CNN: rgb); steps/segment={steps} rounds={rounds} repeats={repeats}")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        workdir = Path(tmp)
        root = make_dataset(workdir / "data", count=max(32, args.batch * (steps + 2) * (rounds + 1) // 2 + 8),
                            size=2 * args.size)
        for method in methods:
            row = {"method": method}
            if not args.skip_training and method not in VARIANTS:
                t = bench_training(method, root, workdir, steps, rounds, args.size, args.batch, args.workers,
                                   args.channels)
                row["train"] = t["ratio"]
                low, high = t["ratio_range"]
                print(f"{method:>12s} train: bare step {1000 * t['bare_step_s']:7.1f} ms, Trainer step "
                      f"{1000 * t['loop_step_s']:7.1f} ms -> {row['train']:.3f}x, median of {rounds} rounds' "
                      f"ratios ({low:.3f}-{high:.3f}; target <= 1.10); loader start-up "
                      f"{1000 * t['startup_s']:.0f} ms once per fit(); over the bare steps' median instead of "
                      f"their mean (the loop side is a mean): {t['ratio_over_median_bare']:.3f}x", flush=True)
            if not args.skip_inference:
                r = bench_inference(method, workdir, repeats, args.size, args.channels)
                row["infer"] = r["ratio"]
                h, w = r["network_shape"]
                print(f"{method:>12s} infer: bare forward at {w}x{h} {1000 * r['bare_forward_s']:7.1f} ms, "
                      f"1920x1080 -> detections {1000 * r['end_to_end_s']:7.1f} ms -> {row['infer']:.3f}x "
                      f"(median of {repeats} repetitions' ratios; target <= 1.15)", flush=True)
                if "graph_forward_s" in r:
                    row["infer_graph"] = r["ratio_graph"]
                    print(f"{method:>12s} infer: network graph (DenseRegNet + LocNet, as exported to ONNX) "
                          f"{1000 * r['graph_forward_s']:7.1f} ms -> {row['infer_graph']:.3f}x", flush=True)
                if "ratio_folded" in r:
                    print(f"{method:>12s} infer: DenseRegNet as trained (BatchNorms unfolded) "
                          f"{1000 * r['trained_forward_s']:7.1f} ms; the detector's folded copy runs at "
                          f"{r['ratio_folded']:.3f}x its time", flush=True)
            rows.append(row)
    print("\n| method | training step / bare step (<= 1.10) | full-HD inference / bare forward (<= 1.15) | "
          "full-HD inference / exported network graph |")
    print("|---|---:|---:|---:|")
    for row in rows:
        cells = [f"{row[k]:.3f}x{'' if row[k] <= limit else ' (missed)'}" if k in row else "-"
                 for k, limit in (("train", 1.10), ("infer", 1.15), ("infer_graph", 1.15))]
        print(f"| {row['method']} | {cells[0]} | {cells[1]} | {cells[2]} |")


if __name__ == "__main__":
    main()
