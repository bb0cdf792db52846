"""The training CLI's configs and the trainer: every experiment composes and instantiates,
typos are named, the uncertainty weights are optimised, a tiny model overfits."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from fixtures.shapes import write_shapes_dataset
from hydra.errors import ConfigCompositionException, InstantiationException
from hydra.utils import instantiate
from pipeline_helpers import EXPERIMENTS, compose_config, make_trainer, single_thread, tiny_model_config  # noqa: F401

from dataset_contract import open_dataset
from evaluation import evaluate_predictions
from training.inference import GraspPointDetector
from training.train import run

pytestmark = pytest.mark.usefixtures("single_thread")


@pytest.fixture
def shapes_root(tmp_path):
    return write_shapes_dataset(tmp_path / "shapes", count=8, size=48)


def test_the_experiment_list_is_complete():
    assert set(EXPERIMENTS) >= {"pretrain_synthetic", "finetune_vicos", "no_uncertainty", "shared_head", "no_angle",
                                "rgb_only", "no_pretrain", "cpu_demo"}


def test_paper_recipe_defaults():
    cfg = compose_config("train", ["experiment=pretrain_synthetic"])
    assert cfg.model.encoder == "convnext_base" and cfg.data.size == 512 and cfg.data.channels == "rgbd"
    assert cfg.trainer.epochs == 10 and cfg.trainer.batch_size == 4
    assert cfg.optim.optimizer.lr == pytest.approx(1e-4) and cfg.optim.scheduler.power == pytest.approx(0.9)
    fine = compose_config("train", ["experiment=finetune_vicos"])
    assert fine.data.size == 768 and fine.trainer.init_from == "runs/pretrain_synthetic/last.pt"
    assert compose_config("train", ["experiment=no_pretrain"]).trainer.init_from is None
    assert compose_config("train", ["experiment=shared_head"]).model.separate_heads is False
    assert compose_config("train", ["experiment=no_angle"]).loss.predict_angle is False
    assert compose_config("train", ["experiment=no_uncertainty"]).loss.uncertainty_weighting is False
    rgb = compose_config("train", ["experiment=rgb_only"])
    assert rgb.model.in_channels == 3 and rgb.data.channels == "rgb"


@pytest.mark.parametrize("experiment", EXPERIMENTS)
def test_every_experiment_instantiates(experiment, shapes_root, vicos_tree):
    cfg = compose_config("train", [f"experiment={experiment}", "model=tiny", f"synthetic_root={shapes_root}",
                                   f"dataset_root={vicos_tree.root}", "localizer=voting", "data.size=64"])
    model = instantiate(cfg.model)
    loss = instantiate(cfg.loss)
    train_set = instantiate(cfg.data.train)
    assert train_set.in_channels == cfg.model.in_channels
    if cfg.data.get("val") is not None:
        assert len(instantiate(cfg.data.val)) > 0
    optimizer = instantiate(cfg.optim.optimizer, _partial_=True)(params=list(model.parameters()) +
                                                                 list(loss.parameters()))
    instantiate(cfg.optim.scheduler, _partial_=True)(optimizer=optimizer, total_iters=10)
    assert instantiate(cfg.localizer) is not None
    outputs = model(train_set[0]["image"][None])
    assert ("orientation" in outputs) == cfg.model.predict_angle


def test_config_typos_are_named(shapes_root):
    with pytest.raises(ConfigCompositionException, match="epochss"):
        compose_config("train", ["trainer.epochss=3"])
    with pytest.raises(ConfigCompositionException, match="pretrain_synthetik"):
        compose_config("train", ["experiment=pretrain_synthetik"])
    cfg = compose_config("train", ["model=tiny", f"synthetic_root={shapes_root}", "+data.train.sizee=32"])
    with pytest.raises(InstantiationException, match="sizee"):
        instantiate(cfg.data.train)
    cfg = compose_config("train", ["model=tiny", f"synthetic_root={shapes_root}", "trainer.resume=maybe",
                                   "localizer=voting"])
    with pytest.raises(ValueError, match="resume"):
        run(cfg)


def test_the_data_options_of_the_docs_compose(shapes_root, vicos_tree):
    """docs/training.md's sample-weights and random-zoom overrides reach the training set."""
    cfg = compose_config("train", ["experiment=cpu_demo", "model=tiny", f"synthetic_root={vicos_tree.root}",
                                   "run_dir=unused", "data.train.cache_dir=null",
                                   "data.train.scale={_target_:training.data.ScaleAugmentation,scale_range:[0.7,1.4]}",
                                   "data.train.sample_weights={configuration:{1:2.0}}"])
    train_set = instantiate(cfg.data.train)
    assert train_set.scale.scale_range == (0.7, 1.4) and train_set.sampling_weights is not None
    assert train_set[(0, 0)]["image"].shape[-2:] == (256, 256)
    plain = compose_config("train", ["experiment=cpu_demo", f"synthetic_root={shapes_root}", "run_dir=unused",
                                     "data.train.cache_dir=null"])
    assert instantiate(plain.data.train).scale is None


def test_channel_mismatch_is_explained(tmp_path, shapes_root):
    with pytest.raises(ValueError, match="in_channels"):
        make_trainer(tmp_path / "run", shapes_root, channels="rgb")


def test_cli_run_trains_validates_and_logs(tmp_path, shapes_root):
    cfg = compose_config("train", [
        "model=tiny", f"synthetic_root={shapes_root}", f"run_dir={tmp_path / 'run'}", "data.size=32",
        "trainer.epochs=1", "trainer.num_workers=0", "trainer.eval_size=null", "trainer.image_log_every_steps=1",
        "trainer.log_every_steps=1", "trainer.progress=false", "localizer=voting",
        f"+data.val={{_target_:training.data.TowelDataset,root:'{shapes_root}',size:32,channels:rgbd}}"])
    metrics = run(cfg)
    assert 0.0 <= metrics["val/f1@20px"] <= 1.0
    assert (tmp_path / "run" / "last.pt").is_file() and (tmp_path / "run" / "best.pt").is_file()
    events = list((tmp_path / "run" / "tensorboard").glob("events.*"))
    assert events and events[0].stat().st_size > 0
    state = torch.load(tmp_path / "run" / "last.pt", weights_only=True)
    assert state["finished"] and state["step"] == 2 and state["config"]["trainer"]["epochs"] == 1


def test_uncertainty_weights_are_in_the_optimizer_and_move(tmp_path, shapes_root):
    trainer = make_trainer(tmp_path / "run", shapes_root)
    loss_params = list(trainer.module.loss.parameters())
    assert len(loss_params) == 2
    optimised = {id(p) for group in trainer.optimizer.param_groups for p in group["params"]}
    assert all(id(p) in optimised for p in loss_params)
    before = [p.detach().clone() for p in loss_params]
    trainer.train_step(next(iter(trainer.loader)))
    assert all(not torch.equal(a, p.detach()) for a, p in zip(before, loss_params))


def test_cpu_precision_and_memory_format_options(tmp_path, shapes_root):
    """amp=bf16 opts in to CPU autocast, fp16 needs a GPU; channels_last and the contiguous
    layout train the same model to the same loss (the layout is not part of the result)."""
    from training.train import AmpSettings

    assert AmpSettings.resolve("auto", torch.device("cpu")).enabled is False
    bf16 = AmpSettings.resolve("bf16", torch.device("cpu"))
    assert bf16.enabled and bf16.dtype == torch.bfloat16 and not bf16.use_scaler
    with pytest.raises(ValueError, match="fp16 needs a CUDA device"):
        AmpSettings.resolve("fp16", torch.device("cpu"))
    # native: bf16 only where the CPU has bf16 units (emulated bf16 would slow a step down)
    assert AmpSettings.resolve("native", torch.device("cpu"), cpu_bf16=True) == bf16
    assert AmpSettings.resolve("native", torch.device("cpu"), cpu_bf16=False).enabled is False
    with pytest.raises(ValueError, match="amp must be one of auto, native"):
        AmpSettings.resolve("bf61", torch.device("cpu"))
    losses = {}
    for channels_last in (True, False):
        trainer = make_trainer(tmp_path / f"run_{channels_last}", shapes_root, augment=False,
                               channels_last=channels_last)
        batch = next(iter(trainer.loader))
        losses[channels_last] = trainer.train_step(batch)[0]
        layout = trainer.module.model.encoder if hasattr(trainer.module.model, "encoder") else trainer.module.model
        weight = next(p for p in layout.parameters() if p.dim() == 4)
        assert weight.is_contiguous(memory_format=torch.channels_last) == channels_last
    assert math.isclose(losses[True], losses[False], rel_tol=1e-4)
    mixed = make_trainer(tmp_path / "run_bf16", shapes_root, augment=False, amp="bf16")
    assert math.isfinite(mixed.train_step(next(iter(mixed.loader)))[0])


def test_time_budget_stops_and_resumes(tmp_path, shapes_root):
    trainer = make_trainer(tmp_path / "run", shapes_root, epochs=50, max_minutes=1e-6)
    trainer.fit()
    assert trainer.step == 1 and not trainer.finished
    again = make_trainer(tmp_path / "run", shapes_root, epochs=50, max_minutes=1e-6)
    assert again.step == 1
    again.fit()
    assert again.step == 1  # budget spent: a rerun does not train
    more = make_trainer(tmp_path / "run", shapes_root, epochs=50, max_minutes=1.0, max_steps=3)
    more.fit()
    assert more.step == 3 and more.elapsed_seconds > trainer.elapsed_seconds


def test_fit_to_budget_ends_the_schedule_at_zero_inside_the_budget(tmp_path, shapes_root):
    """4000 planned steps cannot fit a 6-second budget: the trainer times its first steps,
    ends the poly schedule where the budget ends (learning rate 0 there, not cut mid-way),
    finishes, and a rerun keeps that schedule instead of training on."""
    budget_minutes = 6.0 / 60
    trainer = make_trainer(tmp_path / "run", shapes_root, epochs=2000, max_minutes=budget_minutes, fit_to_budget=True)
    assert trainer.total_steps == 4000
    trainer.fit()
    assert trainer.budget_fitted and trainer.finished
    assert 30 <= trainer.step == trainer.schedule_steps < trainer.total_steps
    assert trainer.scheduler.get_last_lr()[0] == pytest.approx(0.0, abs=1e-12)
    again = make_trainer(tmp_path / "run", shapes_root, epochs=2000, max_minutes=budget_minutes, fit_to_budget=True)
    assert (again.step, again.schedule_steps, again.finished) == (trainer.step, trainer.schedule_steps, True)
    again.fit()
    assert again.step == trainer.step


def test_fit_to_budget_refits_when_the_pace_changes_and_still_ends_at_zero(tmp_path, shapes_root):
    """A machine that slows down after the first timing (checkpoints, a busy neighbour):
    the refit shortens the schedule from where it stands; one that speeds up again gets
    the steps back, never more than the planned epochs; and the recursive poly update
    reaches zero exactly at the final end."""
    trainer = make_trainer(tmp_path / "run", shapes_root, epochs=2000, max_minutes=1.0, fit_to_budget=True)
    for _ in range(300):
        trainer.optimizer.step()
        trainer.scheduler.step()
    trainer.step, trainer.elapsed_seconds = 100, 10.0
    trainer._fit_schedule(0.1)   # (0.95 * 60 - 10) / 0.1 = 470 more steps
    assert trainer.schedule_steps == trainer.scheduler.total_iters == 570
    trainer.step, trainer.elapsed_seconds = 300, 40.0
    trainer._fit_schedule(0.2)   # (57 - 40) / 0.2 = 85 more
    assert trainer.schedule_steps == trainer.scheduler.total_iters == 385
    trainer._fit_schedule(0.1)   # faster again: (57 - 40) / 0.1 = 170 more
    assert trainer.schedule_steps == trainer.scheduler.total_iters == 470
    trainer._fit_schedule(0.001)  # far faster: capped at the planned 4000 steps
    assert trainer.schedule_steps == trainer.total_steps == 4000
    trainer._fit_schedule(0.2)
    assert trainer.schedule_steps == 385
    assert trainer.scheduler.get_last_lr()[0] > 0
    for _ in range(85):
        trainer.optimizer.step()
        trainer.scheduler.step()
    assert trainer.scheduler.get_last_lr()[0] == pytest.approx(0.0, abs=1e-12)


def test_a_short_fitted_schedule_is_refitted_every_tenth_of_it(tmp_path, shapes_root):
    """A schedule fitted to 75 steps is not left alone until step 100: when the machine slows
    to twice the timed pace after the first fit, the clock refits it within a tenth of the
    schedule, from where it stands."""
    trainer = make_trainer(tmp_path / "run", shapes_root, epochs=2000, max_minutes=0.1, fit_to_budget=True)
    pace_start = (5, 0.5)
    trainer.step, trainer.elapsed_seconds = 30, 0.5 + 25 * 0.07   # 25 timed steps at 0.07 s
    trainer._time_steps(30, pace_start)
    assert trainer.schedule_steps == 30 + math.floor((0.95 * 6 - 2.25) / 0.07) == 79
    refits = []
    for step in range(31, 79):
        trainer.step, trainer.elapsed_seconds = step, trainer.elapsed_seconds + 0.14
        before = trainer.schedule_steps
        trainer._time_steps(step, pace_start)
        if trainer.schedule_steps != before:
            refits.append(step)
    assert refits and refits[0] <= 30 + 79 // 10   # refitted within a tenth of the schedule
    assert trainer.schedule_steps < 79 and trainer.scheduler.total_iters == trainer.schedule_steps


def test_fit_to_budget_keeps_a_schedule_that_fits(tmp_path, shapes_root):
    trainer = make_trainer(tmp_path / "run", shapes_root, epochs=20, max_minutes=10.0, fit_to_budget=True)
    trainer.fit()
    assert trainer.budget_fitted and trainer.finished and trainer.step == trainer.schedule_steps == 40
    with pytest.raises(ValueError, match="fit_to_budget"):
        make_trainer(tmp_path / "other", shapes_root, max_minutes=1.0, fit_to_budget=True,
                     make_scheduler=lambda optimizer, total_iters: torch.optim.lr_scheduler.StepLR(optimizer, 10))


@pytest.mark.slow
def test_tiny_model_overfits_and_detects_at_the_original_scale(tmp_path):
    """A few samples at 96x96, trained at 64x64: F1 >= 0.95 at 5 px on them, both through
    the validation path and through GraspPointDetector on the original-size images."""
    root = write_shapes_dataset(tmp_path / "four", count=4, size=96, seed=1)
    trainer = make_trainer(tmp_path / "run", root, size=64, epochs=90, augment=False, val_root=root, lr=2e-3,
                           validate_every_epochs=90, peak_threshold=0.2)
    metrics = trainer.fit()
    assert metrics["val/f1@5px"] >= 0.95, metrics
    detector = GraspPointDetector.from_checkpoint(tmp_path / "run" / "last.pt", localizer="voting", threshold=0.2)
    samples = list(open_dataset(root))
    predictions = {s.key: detector.predict(s.load_rgb(), s.load_depth_mm()).to_prediction() for s in samples}
    results = evaluate_predictions(samples, predictions, eval_size=None, breakdown_tags=())
    assert results["metrics"]["f1@5px"] >= 0.95, results["metrics"]
    assert results["metrics"]["orient_error_deg@5px"] < 15
    assert all(p.image_size == (96, 96) for p in predictions.values())
    assert math.isfinite(results["metrics"]["loc_error_px@5px"])
    assert np.all([(p.points >= 0).all() and (p.points < 96).all() for p in predictions.values()])
