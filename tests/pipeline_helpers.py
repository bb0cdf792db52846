"""Helpers shared by the training-pipeline tests: tiny configs, trainers and checkpoints.

Everything runs through the same code paths as the paper-scale configs, only smaller:
timm's test ConvNeXt (conf/model/tiny.yaml), tiny images, CPU."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from hydra import compose, initialize_config_dir
from hydra.utils import instantiate
from omegaconf import OmegaConf

from evaluation import evaluate_predictions
from training.data import PaperAugmentation, TowelDataset
from training.localization import build_localizer
from training.losses import CeDiRNetLoss
from training.train import Trainer

CONF = Path(__file__).resolve().parents[1] / "conf"
EXPERIMENTS = sorted(p.stem for p in (CONF / "experiment").glob("*.yaml"))


@pytest.fixture
def single_thread():
    """One torch thread per test: tiny models gain nothing from two, and on a shared,
    oversubscribed machine OpenMP spin-waiting made them ~8x slower."""
    previous = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(previous)


def tiny_model_config(**changes) -> dict:
    return {**OmegaConf.to_container(OmegaConf.load(CONF / "model" / "tiny.yaml")), **changes}


def compose_config(config_name: str, overrides: list[str]):
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        return compose(config_name=config_name, overrides=overrides)


def make_trainer(run_dir: Path, train_root: Path, size: int = 32, epochs: int = 2, batch_size: int = 4,
                 max_steps: int | None = None, augment: bool = True, val_root: Path | None = None,
                 model_config: dict | None = None, lr: float = 1e-3, channels: str = "rgbd",
                 depth_encoding: str = "absolute", resize: str = "stretch", **kwargs) -> Trainer:
    """A Trainer on a tiny model, seeded so two calls build identical runs (``resize``:
    the data's resize mode; short_side trains on random crops, validates whole frames)."""
    config = model_config or tiny_model_config()
    torch.manual_seed(0)
    train_set = TowelDataset(train_root, size=size, channels=channels, seed=0, depth_encoding=depth_encoding,
                             augmentation=PaperAugmentation() if augment else None, resize=resize, crop=True)
    val_set = TowelDataset(val_root, size=size, channels=channels, resize=resize) if val_root else None
    defaults = {"device": "cpu", "eval_size": None, "progress": False, "tensorboard": False, "peak_threshold": 0.3,
                "checkpoint_every_steps": 0, "evaluator": evaluate_predictions}
    return Trainer(model=instantiate(config), loss=CeDiRNetLoss(predict_angle=config["predict_angle"]),
                   model_config=config, train_set=train_set, val_set=val_set,
                   make_optimizer=lambda params: torch.optim.Adam(params, lr=lr),
                   make_scheduler=kwargs.pop("make_scheduler", lambda optimizer, total_iters:
                                             torch.optim.lr_scheduler.PolynomialLR(optimizer, total_iters=total_iters,
                                                                                   power=0.9)),
                   run_dir=run_dir, localizer=build_localizer(kind="voting"), epochs=epochs, batch_size=batch_size,
                   max_steps=max_steps, **{**defaults, **kwargs})


def one_step_checkpoint(folder: Path) -> Path:
    """A tiny RGB-D run of one step on four shapes images (the real trainer, checkpoint and
    all): ``folder``/run/last.pt, for the tests that need a checkpoint but not a good model."""
    from fixtures.shapes import write_shapes_dataset

    make_trainer(folder / "run", write_shapes_dataset(folder / "shapes", count=4, size=48), size=64, max_steps=1).fit()
    return folder / "run" / "last.pt"


def run_or_skip_without_gl(run, cfg):
    """``run(cfg)``, skipped (not failed) where off-screen rendering (EGL/OSMesa) is unavailable."""
    try:
        return run(cfg)
    except Exception as error:
        if "GL" in str(error) or "render" in str(error).lower():
            pytest.skip(f"off-screen rendering unavailable: {error}")
        raise
