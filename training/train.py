"""The DenseRegNet training loop: AMP, DDP, atomic checkpoints, exact resume, validation.

``run(cfg)`` (called by ``python -m training``) builds every object from its config node
and hands them to :class:`Trainer`, which never sees the config itself. The loop:

* optimises the model AND the loss's learnable uncertainty weights (the reference
  implementation left the latter out of the optimizer, so they never moved);
* steps the polynomial LR schedule per iteration over the whole planned run
  (``epochs`` x steps per epoch), so a run stopped early or resumed keeps its schedule;
* writes last.pt atomically with the full state (see training.checkpoint) and resumes
  from it exactly: same sample order, same augmentation, same dropout masks;
* is generic over a *method* (training.methods): the model, its targets and loss, and
  its decoding; CeDiRNet-3DoF (``method=cedirnet``, the default) is one of them;
* validates with the evaluator it is handed (``evaluator``: samples, predictions ->
  results; ``evaluation.evaluate_predictions`` from the config), so this package never
  imports the evaluation package, and keeps best.pt;
* stops cleanly at a time budget (``max_minutes``), counted over resumed segments too;
  with ``fit_to_budget`` it first measures its own pace and, when the planned steps would
  not fit, shortens the LR schedule so that it still decays to zero inside the budget.
"""

from __future__ import annotations

import math
import random
import time
from collections.abc import Callable
from contextlib import nullcontext
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn
from tqdm import tqdm

from dataset_contract.depth import CHANNEL_MODES
from dataset_contract.io import remove_stale_temp_files
from training.checkpoint import (
    SIZE_ORDER,
    CheckpointError,
    capture_rng_state,
    check_model_config,
    load_checkpoint,
    load_model_weights,
    restore_rng_state,
    save_checkpoint,
)
from training.data import TowelDataset, build_loader
from training.distributed import (
    DistributedContext,
    barrier,
    broadcast_flag,
    broadcast_scalar,
    cleanup_distributed,
    local_rank_from_env,
    pick_device,
    setup_distributed,
)
from training.methods import CeDiRNetMethod, Method
from training.methods.cedirnet import field_image  # noqa: F401  (kept importable from here)
from training.warmup import scaled_learning_rate, warmup_factor
from training.weight_average import WeightAverage

LAST = "last.pt"
BEST = "best.pt"
#: fit_to_budget: steps skipped before timing (loader start-up, first-call allocations), then timed
FIT_WARMUP_STEPS = 5
FIT_MEASURE_STEPS = 25
#: fit_to_budget: the schedule is fitted again every this many steps, at the pace measured so far
#: (checkpoints, epoch starts and a machine that slows down all count), and more often when the
#: whole schedule is short: every tenth of it, at least every FIT_REFIT_MIN_STEPS (a 75-step fit
#: with no refit before step 100 ran out of its budget at step ~60 on a machine that slowed down)
FIT_REFIT_EVERY_STEPS = 100
FIT_REFIT_MIN_STEPS = 5
#: fit_to_budget: share of the budget the shortened schedule may fill (checkpoints, logging, noise)
BUDGET_FILL = 0.95


def seed_everything(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed % 2**32)
    torch.manual_seed(seed)


class TrainingModule(nn.Module):
    """The network and its loss as one module, so DDP also averages the gradients of the
    loss's learnable uncertainty weights across processes. The method (not a module: it
    holds only frozen parts and settings) says how a batch becomes a loss."""

    def __init__(self, model: nn.Module, loss: nn.Module, method: Method | None = None) -> None:
        super().__init__()
        self.model = model
        self.loss = loss
        self.method = method or Method()

    def forward(self, image: torch.Tensor, targets: dict[str, torch.Tensor],
                corners: list[torch.Tensor] | None = None, angles: list[torch.Tensor] | None = None
                ) -> tuple[torch.Tensor, dict[str, torch.Tensor], dict[str, torch.Tensor]]:
        return self.method.training_forward(self.model, self.loss, image, targets, corners or [], angles or [])


def cpu_has_bf16_units() -> bool:
    """Whether this CPU multiplies bf16 natively (AVX512-BF16 or AMX tiles). Elsewhere CPU
    autocast emulates bf16 and a step gets slower, not faster."""
    probes = ("_is_avx512_bf16_supported", "_is_amx_tile_supported")
    return any(bool(getattr(torch.cpu, name, lambda: False)()) for name in probes)


AMP_MODES = ("auto", "native", "off", "bf16", "fp16")


@dataclass(frozen=True)
class AmpSettings:
    """Mixed precision: bf16 on GPUs that support it (no scaler needed), fp16 with a
    GradScaler on older GPUs. On CPU ``auto`` means off (fp32 is the safe default);
    ``native`` is ``auto`` on a GPU and bf16 autocast on a CPU with bf16 units
    (:func:`cpu_has_bf16_units`), off on one without: the CPU demo recipe's step went from
    255 to 190 ms on a 2-core AMD EPYC with AVX512-BF16 (benchmarks/bench_precision.py) and
    was 6 % faster on a Xeon, while emulated bf16 would slow it down. ``bf16`` forces CPU autocast either way."""

    enabled: bool
    dtype: torch.dtype
    use_scaler: bool

    @staticmethod
    def resolve(mode: str, device: torch.device, cpu_bf16: bool | None = None) -> AmpSettings:
        """``cpu_bf16``: whether the CPU has bf16 units (None: ask :func:`cpu_has_bf16_units`)."""
        if mode not in AMP_MODES:
            raise ValueError(f"amp must be one of {', '.join(AMP_MODES)}, got {mode!r}")
        if device.type != "cuda" and mode == "native":
            mode = "bf16" if (cpu_has_bf16_units() if cpu_bf16 is None else cpu_bf16) else "off"
        if mode == "off" or (device.type != "cuda" and mode == "auto"):
            return AmpSettings(False, torch.float32, False)
        if device.type != "cuda":
            if mode == "fp16":
                raise ValueError(f"amp=fp16 needs a CUDA device; use amp=bf16, amp=native or amp=off on {device}")
            return AmpSettings(True, torch.bfloat16, False)
        if mode in ("auto", "native"):
            mode = "bf16" if torch.cuda.is_bf16_supported() else "fp16"
        return AmpSettings(True, torch.bfloat16 if mode == "bf16" else torch.float16, mode == "fp16")


def sigma_values(loss: nn.Module) -> dict[str, float]:
    """The loss's learnable uncertainty parameters as plain numbers, for logging."""
    return {name: float(p.detach().float().mean()) for name, p in loss.named_parameters()}


class Trainer:
    """Train a method's model with explicit arguments (see ``run`` for how a config fills them).

    Args:
        model: the method's network (DenseRegNet for CeDiRNet); ``model_config`` is its
            resolved config, stored in checkpoints.
        loss: the method's loss module (CeDiRNetLoss; its parameters are optimised too).
        method: a training.methods.Method; None: CeDiRNet-3DoF decoded by ``localizer``.
            The trainer installs the method's per-item target builder on ``train_set``.
        evaluator: (samples, predictions, eval_size=, score_threshold=, eval_resize=) ->
            results dict with a "metrics" mapping (evaluation.evaluate_predictions); None:
            no validation.
        train_set / val_set: TowelDataset items (val_set None: no validation).
        make_optimizer: params -> optimizer.  make_scheduler: (optimizer, total_steps) -> scheduler.
        localizer: CeDiRNet only, when ``method`` is None: direction (B, 3, H, W) -> heatmap
            (B, 1, H, W), frozen; used for validation and the TensorBoard heatmap images.
        run_dir: where last.pt, best.pt, tensorboard/ and metrics go.
        resume: "auto" (resume from run_dir/last.pt when it exists), True (must exist), False.
        init_from: checkpoint whose model weights start the run (fine-tuning).
        max_minutes: stop after this much training time (all resumed segments together).
        fit_to_budget: with ``max_minutes``, time FIT_MEASURE_STEPS steps (after
            FIT_WARMUP_STEPS) and, when the planned steps would not fit the budget at that
            pace, end the schedule earlier: PolynomialLR's ``total_iters`` becomes the steps
            that fit, so the learning rate reaches zero when the budget ends instead of
            being cut at a fifth of its peak (the demo's 2000 steps on a machine 1.65x
            slower than planned stopped at step 1602). It is fitted again every
            FIT_REFIT_EVERY_STEPS steps (every tenth of a schedule shorter than 1000 steps)
            at the pace measured since the first timing, which
            includes checkpoints and epoch starts (a first fit alone, from 25 bare steps,
            still ran out of time at step 1800 of 1836). A refit may also lengthen the
            schedule again, up to the planned steps, when the pace has improved (a demo whose
            pace read 0.646 s at step 100 ended at step 1673 after 16.2 of its 19 minutes);
            the recursive poly update reaches zero at the new end either way. The schedule
            is stored in the checkpoint, so a resumed run keeps it.
        max_steps: stop after this global step (tests, smoke runs); the LR schedule still
            spans ``epochs``.
        amp: "auto", "native" (as auto on a GPU, bf16 on a CPU with bf16 units), "off",
            "bf16" (GPU, or CPU autocast) or "fp16" (GPU, with a GradScaler); see AmpSettings.
        channels_last: NHWC model and inputs (faster convolutions on CPU and GPU alike).
        flush_denormal: on a CPU, treat subnormal floats as zero (process-wide,
            ``torch.set_flush_denormal``). x86 arithmetic on subnormals is 10-100x slower,
            and a training run makes them: Faster R-CNN's step went from 1.2 s to 3.4 s
            after 15 steps without it, 0.9-1.0 s throughout with it (benchmarks/bench_methods.py).
            Values below 1.2e-38 carry nothing a network can use.
        warmup_steps: ramp the learning rate linearly over the first this many steps
            (training/warmup.py); 0: the scheduled rate from step 0, as the paper.
        ema_decay: keep an exponential moving average of the model's weights (with a
            warm-up, training/weight_average.py) and deploy it: checkpoints store the average
            as ``model`` (what evaluation, release and inference load) and the optimiser's
            own weights as ``trained_model`` (what a resumed run continues from); validation
            scores the average. None: no average, the last step's weights are deployed.
    """

    def __init__(self, model: nn.Module, loss: nn.Module, model_config: dict[str, Any], train_set: TowelDataset,
                 val_set: TowelDataset | None, make_optimizer: Callable[..., torch.optim.Optimizer],
                 make_scheduler: Callable[..., Any], run_dir: str | Path, localizer: nn.Module | None = None,
                 config: dict[str, Any] | None = None, epochs: int = 10, batch_size: int = 4, num_workers: int = 0,
                 seed: int = 0, device: str = "auto", amp: str = "auto", resume: bool | str = "auto",
                 init_from: str | None = None, max_minutes: float | None = None, max_steps: int | None = None,
                 validate_every_epochs: int = 1, checkpoint_every_steps: int = 500, log_every_steps: int = 20,
                 image_log_every_steps: int = 500, peak_threshold: float = 0.1,
                 eval_size: tuple[int, int] | None = None,
                 best_metric: str = "f1@20px", grad_clip: float | None = None, progress: bool = True,
                 tensorboard: bool = True, channels_last: bool = True, method: Method | None = None,
                 evaluator: Callable[..., dict[str, Any]] | None = None, flush_denormal: bool = True,
                 fit_to_budget: bool = False, ema_decay: float | None = None, warmup_steps: int = 0) -> None:
        self.context: DistributedContext = setup_distributed(pick_device(device, local_rank_from_env()))
        self.device = pick_device(device, self.context.local_rank)
        if flush_denormal and self.device.type == "cpu":
            torch.set_flush_denormal(True)   # False (a no-op) where the CPU cannot
        self.amp = AmpSettings.resolve(amp, self.device)
        self.run_dir = Path(run_dir)
        self.model_config = model_config
        self.config = config or {}
        self.train_set, self.val_set = train_set, val_set
        self.train_digest = train_set.content_digest()  # checked on resume, see _resume
        self.epochs, self.batch_size, self.seed = int(epochs), int(batch_size), int(seed)
        self.max_minutes, self.max_steps = max_minutes, max_steps
        self.validate_every_epochs = validate_every_epochs
        self.checkpoint_every_steps = checkpoint_every_steps
        self.log_every_steps, self.image_log_every_steps = log_every_steps, image_log_every_steps
        self.peak_threshold, self.eval_size = peak_threshold, (tuple(eval_size) if eval_size else None)
        self.best_metric_name = best_metric
        self.grad_clip = grad_clip
        self.progress = progress and self.context.is_main
        expected_channels = model_config.get("in_channels")
        if expected_channels is not None and CHANNEL_MODES[train_set.channels] != expected_channels:
            raise ValueError(f"data channels={train_set.channels!r} gives {CHANNEL_MODES[train_set.channels]} "
                             f"input channels but model.in_channels={expected_channels}; set both (rgb <-> 3, "
                             "rgbd <-> 4)")

        # NHWC activations: 1.6x faster CPU training of the demo model (oneDNN), and the layout
        # tensor cores prefer under AMP. Parameters keep their values; checkpoints are unaffected.
        self.memory_format = torch.channels_last if channels_last else torch.contiguous_format
        if method is None:
            method = CeDiRNetMethod(localizer) if localizer is not None else None
        self.method = method.to(self.device) if method is not None else None
        self.localizer = getattr(self.method, "localizer", None)
        self.evaluator = evaluator
        builder = self.method.target_builder() if self.method is not None else None
        if builder is not None and getattr(train_set, "targets", None) is None:
            train_set.targets = builder
        self.module = TrainingModule(model.to(memory_format=self.memory_format), loss, self.method).to(self.device)
        self.loader, self.sampler = build_loader(train_set, self.batch_size, shuffle=True, seed=self.seed,
                                                 num_workers=num_workers, rank=self.context.rank,
                                                 world_size=self.context.world_size)
        self.steps_per_epoch = math.ceil(self.sampler.per_rank / self.batch_size)
        self.total_steps = self.epochs * self.steps_per_epoch
        self.optimizer = make_optimizer(params=list(self.module.parameters()))
        warmup_factor(0, int(warmup_steps))  # checks the value before anything runs
        self.warmup_steps = int(warmup_steps)
        self.scheduler = make_scheduler(optimizer=self.optimizer, total_iters=self.total_steps)
        self.fit_to_budget = bool(fit_to_budget) and max_minutes is not None
        if self.fit_to_budget and not isinstance(self.scheduler, torch.optim.lr_scheduler.PolynomialLR):
            raise ValueError("trainer.fit_to_budget shortens a PolynomialLR schedule (optim.scheduler); got "
                             f"{type(self.scheduler).__name__}: set trainer.fit_to_budget=false")
        #: steps the LR schedule runs (total_steps, or fewer once fit_to_budget has decided)
        self.schedule_steps = self.total_steps
        self.budget_fitted = False
        self.scaler = torch.amp.GradScaler("cuda", enabled=self.amp.use_scaler)
        self.epoch = self.step = self.step_in_epoch = 0
        self.elapsed_seconds = 0.0
        self.best_metric = -math.inf
        self.metrics: dict[str, float] = {}
        self.finished = False
        self.average: WeightAverage | None = None

        last = self.run_dir / LAST
        if self.context.is_main:  # a kill between fsync and rename leaves a complete, never renamed temp file
            removed = remove_stale_temp_files(self.run_dir, (LAST, BEST))
            if removed:
                tqdm.write(f"[train] removed {len(removed)} stale temporary checkpoint file(s) in {self.run_dir}")
        if resume not in ("auto", True, False):
            raise ValueError(f"resume must be auto, true or false, got {resume!r}")
        if resume is True and not last.is_file():
            raise CheckpointError(last, "resume=true but there is no checkpoint to resume from")
        resumed = None
        if resume in ("auto", True) and last.is_file():
            resumed = self._resume(last)
        elif init_from:
            self._init_weights(Path(init_from))
        if ema_decay is not None:  # built from the weights the run starts from, resumed or not
            self.average = WeightAverage(self.module.model, decay=ema_decay)
            if resumed is not None and "trained_model" in resumed:  # the run kept an average: continue it
                load_model_weights(last, self.average.module, resumed["model"], what="weight average")
                self.average.updates = int(resumed.get("weight_average", {}).get("updates", 0))

        self.parallel = self.module
        if self.context.enabled:
            self.parallel = nn.parallel.DistributedDataParallel(
                self.module, device_ids=[self.device.index] if self.device.type == "cuda" else None)
        self.writer = None
        if tensorboard and self.context.is_main:
            from torch.utils.tensorboard import SummaryWriter

            self.writer = SummaryWriter(str(self.run_dir / "tensorboard"))

    # -- state --------------------------------------------------------------------------

    def _init_weights(self, path: Path) -> None:
        state = load_checkpoint(path)
        check_model_config(path, state["model_config"], self.model_config)
        load_model_weights(path, self.module.model, state["model"])

    def _resume(self, path: Path) -> dict[str, Any]:
        state = load_checkpoint(path, map_location=self.device, require_resume_state=True)
        check_model_config(path, state["model_config"], self.model_config)
        # A run with a weight average stores the optimiser's weights apart from the deployed average.
        load_model_weights(path, self.module.model, state.get("trained_model", state["model"]))
        load_model_weights(path, self.module.loss, state["loss"], what="loss")
        if state.get("total_steps") not in (None, self.total_steps):
            raise CheckpointError(path, f"the run planned {state['total_steps']} steps but this config plans "
                                        f"{self.total_steps} (epochs, batch size or dataset changed); use a new "
                                        "run_dir or resume=false")
        trained_on = state.get("data", {}).get("train_digest")
        if trained_on not in (None, self.train_digest):
            raise CheckpointError(path, f"this run trained on other data than {self.train_set.root} holds now "
                                        "(samples regenerated, relabelled or replaced since); use a new run_dir "
                                        "or resume=false")
        self.optimizer.load_state_dict(state["optimizer"])
        self.scheduler.load_state_dict(state["scheduler"])
        if state["scaler"]:
            self.scaler.load_state_dict(state["scaler"])
        restore_rng_state(state["rng"])
        self.epoch, self.step, self.step_in_epoch = int(state["epoch"]), int(state["step"]), int(state["step_in_epoch"])
        self.elapsed_seconds = float(state.get("elapsed_seconds", 0.0))
        self.best_metric = float(state.get("best_metric", -math.inf))
        self.metrics = dict(state.get("metrics", {}))
        self.finished = bool(state.get("finished", False))
        self.schedule_steps = int(state.get("schedule_steps", self.total_steps))
        self.budget_fitted = bool(state.get("budget_fitted", False))
        return state

    def state_dict(self) -> dict[str, Any]:
        trained = self.module.model.state_dict()
        averaged = {} if self.average is None else {
            "trained_model": trained, "weight_average": self.average.state_dict()}
        return {
            "model_config": self.model_config, "config": self.config,
            "model": trained if self.average is None else self.average.weights(), **averaged,
            "loss": self.module.loss.state_dict(),
            "optimizer": self.optimizer.state_dict(), "scheduler": self.scheduler.state_dict(),
            "scaler": self.scaler.state_dict() if self.amp.use_scaler else {},
            "rng": capture_rng_state(), "epoch": self.epoch, "step": self.step,
            "step_in_epoch": self.step_in_epoch, "total_steps": self.total_steps,
            "schedule_steps": self.schedule_steps, "budget_fitted": self.budget_fitted,
            "elapsed_seconds": self.elapsed_seconds, "best_metric": self.best_metric,
            "metrics": self.metrics, "finished": self.finished,
            "method": self.method.name if self.method is not None else "cedirnet",
            "data": {"size": list(self.train_set.size), "size_order": SIZE_ORDER,  # (width, height)
                     "channels": self.train_set.channels, "max_depth_m": self.train_set.max_depth_m,
                     "depth_encoding": self.train_set.depth_encoding,
                     "resize": self.train_set.resize, "train_digest": self.train_digest},
        }

    def save(self, name: str = LAST) -> None:
        if self.context.is_main:
            save_checkpoint(self.run_dir / name, self.state_dict())
        barrier(self.context)

    # -- loop ---------------------------------------------------------------------------

    def _autocast(self):
        if not self.amp.enabled:
            return nullcontext()
        return torch.autocast(device_type=self.device.type, dtype=self.amp.dtype)

    def train_step(self, batch: dict[str, Any]) -> tuple[float, dict[str, float], dict[str, torch.Tensor]]:
        """One optimiser step on a batch; returns (loss, loss parts, outputs)."""
        image = batch["image"].to(self.device, non_blocking=True).contiguous(memory_format=self.memory_format)
        targets = {k: v.to(self.device, non_blocking=True) for k, v in batch["targets"].items()}
        self.optimizer.zero_grad(set_to_none=True)
        with self._autocast():
            loss, parts, outputs = self.parallel(image, targets, batch["corners"], batch["angles"])
        if not torch.isfinite(loss):
            raise FloatingPointError(f"loss is {loss.item()} at step {self.step} (epoch {self.epoch}); lower the "
                                     "learning rate or check the data")
        self.scaler.scale(loss).backward()
        if self.grad_clip:
            self.scaler.unscale_(self.optimizer)
            nn.utils.clip_grad_norm_(self.module.parameters(), self.grad_clip)
        with scaled_learning_rate(self.optimizer, warmup_factor(self.step, self.warmup_steps)):
            self.scaler.step(self.optimizer)
        self.scaler.update()
        self.scheduler.step()
        if self.average is not None:
            self.average.update()
        return float(loss.detach()), {k: float(v.detach()) for k, v in parts.items()}, outputs

    def _out_of_budget(self, segment_start: float, segment_base: float) -> bool:
        over = False
        if self.max_steps is not None and self.step >= self.max_steps:
            over = True
        if self.max_minutes is not None and segment_base + time.monotonic() - segment_start >= 60 * self.max_minutes:
            over = True
        return broadcast_flag(over, self.context, self.device)

    def _fit_schedule(self, pace_seconds: float) -> None:
        """End the LR schedule at the steps that fit the rest of the budget at this pace, never
        past the planned epochs: shorter when the machine is slower than planned, longer again
        (up to the plan) when it has sped up since an earlier fit."""
        first = not self.budget_fitted
        self.budget_fitted = True
        remaining = BUDGET_FILL * 60 * self.max_minutes - self.elapsed_seconds
        fits = min(self.total_steps, self.step + max(1, math.floor(remaining / pace_seconds)))
        if fits == self.schedule_steps:
            return
        self.schedule_steps = fits
        self.scheduler.total_iters = fits  # the recursive poly update continues to 0 at `fits`
        if first:
            tqdm.write(f"[train] {pace_seconds:.3f} s a step: the schedule's {self.total_steps} steps do not "
                       f"fit {self.max_minutes} min, so it ends at step {fits} (trainer.fit_to_budget)")
        else:
            tqdm.write(f"[train] step {self.step}: {pace_seconds:.3f} s a step so far, the schedule now ends at "
                       f"step {fits} (trainer.fit_to_budget)")

    def _time_steps(self, segment_steps: int, pace_start: tuple[int, float] | None) -> tuple[int, float] | None:
        """fit_to_budget's clock: start timing after the warm-up, fit once the first steps are
        timed, then again every FIT_REFIT_EVERY_STEPS (a tenth of a short schedule); returns the
        (step, seconds) timing started at."""
        if not self.fit_to_budget:
            return pace_start
        if segment_steps == FIT_WARMUP_STEPS:
            return (self.step, self.elapsed_seconds)
        if pace_start is None:
            return None
        timed = self.step - pace_start[0]
        every = min(FIT_REFIT_EVERY_STEPS, max(FIT_REFIT_MIN_STEPS, self.schedule_steps // 10))
        if timed == FIT_MEASURE_STEPS or (timed > FIT_MEASURE_STEPS and self.step % every == 0):
            pace = (self.elapsed_seconds - pace_start[1]) / timed
            self._fit_schedule(broadcast_scalar(pace, self.context, self.device))
        return pace_start

    def fit(self) -> dict[str, float]:
        """Train until the planned epochs, the step limit or the time budget; returns metrics."""
        if self.finished or self.step >= self.schedule_steps:
            self.finished = True
            return self.metrics
        if self.max_minutes is not None and self.elapsed_seconds >= 60 * self.max_minutes:
            return self.metrics  # the time budget of this run is spent (raise max_minutes to continue)
        if self.max_steps is not None and self.step >= self.max_steps:
            return self.metrics  # resumed at its step limit: nothing to train (raise max_steps to continue)
        self.run_dir.mkdir(parents=True, exist_ok=True)
        segment_start, segment_base = time.monotonic(), self.elapsed_seconds
        stopped = False
        segment_steps, pace_start = 0, None
        try:
            while self.epoch < self.epochs and not stopped:
                self.module.train()
                self.sampler.set_epoch(self.epoch, skip=self.step_in_epoch * self.batch_size)
                bar = tqdm(self.loader, desc=f"epoch {self.epoch + 1}/{self.epochs}", unit="batch",
                           initial=self.step_in_epoch, total=self.steps_per_epoch, disable=not self.progress,
                           dynamic_ncols=True)
                for batch in bar:
                    loss, parts, outputs = self.train_step(batch)
                    self.step += 1
                    self.step_in_epoch += 1
                    self.elapsed_seconds = segment_base + time.monotonic() - segment_start
                    self._log_step(loss, parts, batch, outputs)
                    segment_steps += 1
                    pace_start = self._time_steps(segment_steps, pace_start)
                    if self.step >= self.schedule_steps:
                        stopped = True
                        break
                    bar.set_postfix(loss=f"{loss:.4f}", lr=f"{self.scheduler.get_last_lr()[0]:.2e}")
                    if self._out_of_budget(segment_start, segment_base):
                        stopped = True
                        break
                    if self.checkpoint_every_steps and self.step % self.checkpoint_every_steps == 0:
                        self.save()
                bar.close()
                if not stopped or self.step_in_epoch >= self.steps_per_epoch:
                    self.epoch += 1
                    self.step_in_epoch = 0
                    if self.val_set is not None and (self.epoch % self.validate_every_epochs == 0
                                                     or self.epoch == self.epochs):
                        self.validate()
                self.save()
            self.finished = self.epoch >= self.epochs or self.step >= self.schedule_steps
            if self.finished and self.val_set is not None and (not self.metrics or self.step_in_epoch):
                self.validate()
            self.save()
        finally:
            if self.writer is not None:
                self.writer.close()
            cleanup_distributed(self.context)
        return self.metrics

    # -- validation and logging ---------------------------------------------------------

    def validate(self) -> dict[str, float]:
        """Evaluate on the validation set (rank 0 predicts; others wait) and keep best.pt."""
        if self.val_set is None or self.method is None or self.evaluator is None:
            return self.metrics
        if self.context.is_main:
            from training.inference import evaluate_model

            deployed = self.module.model if self.average is None else self.average.module
            metrics = evaluate_model(deployed, self.method, self.val_set, self.device,
                                     batch_size=self.batch_size, threshold=self.peak_threshold,
                                     eval_size=self.eval_size, evaluate=self.evaluator)
            metrics = {f"val/{k}": v for k, v in metrics.items()}
            self.metrics = {**metrics, "epoch": float(self.epoch), "step": float(self.step)}
            if self.writer is not None:
                for key, value in metrics.items():
                    if isinstance(value, float) and math.isfinite(value):
                        self.writer.add_scalar(key, value, self.step)
            score = metrics.get(f"val/{self.best_metric_name}", float("nan"))
            if math.isfinite(score) and score > self.best_metric:
                self.best_metric = score
                save_checkpoint(self.run_dir / BEST, self.state_dict())
            shown = ("precision@20px", "recall@20px", "f1@20px", "f1@10px", "f1@5px", "best_f1@20px",
                     "loc_error_px@20px", "orient_error_deg@20px")
            tqdm.write(f"[validation] epoch {self.epoch} step {self.step}: "
                       + ", ".join(f"{k}={metrics[f'val/{k}']:.4f}" for k in shown if f"val/{k}" in metrics))
        barrier(self.context)
        self.module.train()
        return self.metrics

    def _log_step(self, loss: float, parts: dict[str, float], batch: dict[str, Any],
                  outputs: dict[str, torch.Tensor]) -> None:
        if self.writer is None:
            return
        if self.log_every_steps and self.step % self.log_every_steps == 0:
            self.writer.add_scalar("train/loss", loss, self.step)
            for key, value in parts.items():
                self.writer.add_scalar(f"train/{key}", value, self.step)
            for key, value in sigma_values(self.module.loss).items():
                self.writer.add_scalar(f"uncertainty/{key}", value, self.step)
            self.writer.add_scalar("train/lr", self.scheduler.get_last_lr()[0], self.step)
        if self.image_log_every_steps and self.step % self.image_log_every_steps == 0 and self.method is not None:
            with torch.no_grad():
                self.method.log_images(self.writer, batch, outputs, self.step)


def run(cfg: Any) -> dict[str, float]:
    """Build everything from the composed config and train (``python -m training``)."""
    from hydra.utils import instantiate
    from omegaconf import OmegaConf

    seed_everything(int(cfg.seed))
    model_config = OmegaConf.to_container(cfg.model, resolve=True)
    model = instantiate(cfg.model)
    loss = instantiate(cfg.loss)
    method = instantiate(cfg.method)
    evaluator = instantiate(cfg.evaluator) if cfg.get("evaluator") is not None else None
    train_set = instantiate(cfg.data.train, targets=method.target_builder())
    val_set = instantiate(cfg.data.val) if cfg.data.get("val") is not None else None
    trainer = Trainer(
        model=model, loss=loss, model_config=model_config, train_set=train_set, val_set=val_set,
        make_optimizer=instantiate(cfg.optim.optimizer, _partial_=True),
        make_scheduler=instantiate(cfg.optim.scheduler, _partial_=True),
        method=method, evaluator=evaluator, run_dir=cfg.run_dir, config=OmegaConf.to_container(cfg, resolve=True),
        **OmegaConf.to_container(cfg.trainer, resolve=True),
    )
    metrics = trainer.fit()
    if trainer.context.is_main:
        tqdm.write(f"[train] finished={trainer.finished} epoch={trainer.epoch} step={trainer.step} "
                   f"elapsed={trainer.elapsed_seconds / 60:.1f} min; checkpoints in {trainer.run_dir}")
    return metrics
