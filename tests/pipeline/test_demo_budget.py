"""The demo's wall-clock budget: training gets what generation left of it."""

from __future__ import annotations

import pytest
from hydra import compose, initialize_config_dir
from pipeline_helpers import CONF

from dataset_contract.cli import InputError
from pipeline.demo import check_inputs, training_minutes


def demo_config(*overrides: str):
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        return compose(config_name="demo", overrides=list(overrides))


def test_training_gets_what_generation_left_of_the_budget():
    cfg = demo_config("after_training_minutes=1.5")  # 30 min in all, 1.5 after training, at least 5 of training
    assert training_minutes(cfg, 19.0, spent_minutes=5.0) == 19.0      # quick generation: the config's own budget
    assert training_minutes(cfg, 19.0, spent_minutes=14.5) == pytest.approx(14.0)   # slow generation: less training
    assert training_minutes(cfg, 19.0, spent_minutes=29.0) == 5.0      # never under min_training_minutes
    assert training_minutes(cfg, None, spent_minutes=0.0) == pytest.approx(28.5)    # no trainer budget: the demo's
    unbounded = demo_config("budget_minutes=null", "after_training_minutes=1.5")
    assert training_minutes(unbounded, 19.0, spent_minutes=29.0) == 19.0


def test_a_bad_budget_is_named(tmp_path):
    cfg = demo_config(f"out={tmp_path / 'demo'}", "budget_minutes=-3")
    with pytest.raises(InputError, match="budget_minutes"):
        check_inputs(cfg)
    cfg = demo_config(f"out={tmp_path / 'demo'}", "min_training_minutes=0")
    with pytest.raises(InputError, match="min_training_minutes"):
        check_inputs(cfg)


def test_a_bad_flip_count_is_named(tmp_path):
    cfg = demo_config(f"out={tmp_path / 'demo'}", "test_time_flips=3")
    with pytest.raises(InputError, match=r"test_time_flips must be one of \[1, 2, 4\], got 3"):
        check_inputs(cfg)
