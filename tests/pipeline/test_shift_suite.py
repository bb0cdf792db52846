"""The shift suite's bookkeeping (sets from the config, ratios and pass marks, failures kept
as rows) and the check that every configured set's overrides are ones simgen accepts."""

from __future__ import annotations

import math
import subprocess
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf
from pipeline_helpers import CONF

from pipeline.shift_suite import (
    ShiftResult,
    ShiftSet,
    apply_reference,
    evaluate_shift_sets,
    generate_sets,
    headline,
    shift_sets_from_config,
    shift_table,
)


def _demo_config():
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        return compose(config_name="demo")


def test_sets_come_from_the_demo_config_in_order():
    node = OmegaConf.to_container(_demo_config().shift_suite, resolve=True)
    sets = shift_sets_from_config(node)
    assert [s.name for s in sets] == ["in_distribution", "unseen_textures", "small_towel_wide_frame",
                                      "room_furniture", "hard_light", "folded_only", "kinect_v2_frame"]
    by_name = {s.name: s for s in sets}
    assert by_name["unseen_textures"].reuse == "test" and by_name["hard_light"].n == node["n"]
    assert by_name["in_distribution"].n > node["n"]   # every ratio divides by the reference: more towels
    assert by_name["folded_only"].cost > 1 and by_name["hard_light"].cost == 1.0
    assert len({s.seed for s in sets if s.reuse is None}) == 6  # every generated set its own seed
    # one axis each: every set but the texture one keeps the training textures
    assert all("textures.split=train" in s.overrides for s in sets if s.reuse is None)
    with pytest.raises(ValueError, match="shift_suite.sets.x.sed"):
        shift_sets_from_config({"sets": {"x": {"sed": 1}}})
    with pytest.raises(ValueError, match="reference"):
        shift_sets_from_config({"reference": "nope", "sets": {"x": {}}})


def test_ratios_pass_marks_and_failures():
    results = {
        "ref": ShiftResult("ref", "ok", [], metrics={"f1@20px": 0.8}),
        "close": ShiftResult("close", "ok", [], metrics={"f1@20px": 0.76}),
        "far": ShiftResult("far", "ok", [], metrics={"f1@20px": 0.4}),
        "just_under": ShiftResult("just_under", "ok", [], metrics={"f1@20px": 0.7183}),  # ratio 0.898
        "broken": ShiftResult("broken", "failed", ["lights=sun"], error="Traceback\nCould not load 'lights/sun'.\n"
                              "Set the environment variable HYDRA_FULL_ERROR=1 for a complete stack trace."),
    }
    apply_reference(results, "ref", 0.9)
    assert results["ref"].ratio == 1.0 and results["close"].ratio == pytest.approx(0.95)
    assert results["close"].passed is True and results["far"].passed is False
    assert results["broken"].passed is None and math.isnan(results["broken"].ratio)
    markdown = shift_table(results, "ref", 0.9).render("markdown")
    assert "| ref |" in markdown and "reference" in markdown and "| pass |" in markdown and "| fail |" in markdown
    assert "| just_under | 0 | - | - | 71.8 | 0.898 | >= 0.90 | fail |" in markdown  # not a "0.90" that fails
    assert "not run: Could not load 'lights/sun'." in markdown
    assert headline("progress 10%\nValueError: bad key\n") == "ValueError: bad key"
    apply_reference(results, "broken", 0.9)  # a failed reference: no ratios at all, not an error
    assert all(r.passed is None for r in results.values())


def test_a_failing_set_does_not_stop_the_others(tmp_path):
    def fake_generate(out: Path, n, seed, workers, overrides):
        if "lights=sun" in overrides:
            raise subprocess.CalledProcessError(1, ["simgen"], stderr="Could not override 'lights'.")
        return out, 0.0

    evaluated = {"metrics": {"f1@20px": 0.5, "precision@20px": 0.6, "recall@20px": 0.4}, "meta": {"num_images": 3}}
    sets = [ShiftSet("a", overrides=("textures.split=train",)), ShiftSet("b", overrides=("lights=sun",)),
            ShiftSet("c", reuse="test")]
    roots = {"a": tmp_path / "a", "b": tmp_path / "b", "test": tmp_path / "test"}
    import pipeline.shift_suite as suite

    original = suite.evaluate_root
    suite.evaluate_root = lambda *args, **kwargs: evaluated
    try:
        results = evaluate_shift_sets(sets, roots, detector=None, threshold=0.5, candidate_threshold=0.1,
                                      common_overrides=["preset=fast"], workers=1, reference="a", target_ratio=0.9,
                                      reused_overrides={"test": ["textures.split=test"]},
                                      generate_set=fake_generate, log=lambda _: None)
    finally:
        suite.evaluate_root = original
    assert [results[k].status for k in "abc"] == ["ok", "failed", "ok"]
    assert "Could not override 'lights'" in results["b"].error
    assert results["c"].reused == "test" and results["c"].overrides == ["textures.split=test"]
    assert results["c"].passed is True and results["a"].num_images == 3


def test_sets_generate_side_by_side_with_one_simgen_worker_each(tmp_path):
    import threading

    both_running = threading.Barrier(2, timeout=10)   # broken (an error) unless two sets generate at once
    calls = []

    def fake_generate(out: Path, n, seed, workers, overrides):
        calls.append((out.name, workers))
        both_running.wait()
        return out, 4.0

    sets = [ShiftSet("a", overrides=("textures.split=train",)), ShiftSet("b", overrides=("lights=sun",)),
            ShiftSet("c", reuse="test")]
    roots = {"a": tmp_path / "a", "b": tmp_path / "b", "test": tmp_path / "test"}
    generated = generate_sets(sets, roots, ["preset=fast"], workers=2, generate_set=fake_generate)
    assert generated == {"a": (tmp_path / "a", 4.0), "b": (tmp_path / "b", 4.0)}   # the reused set is not generated
    assert sorted(calls) == [("a", 1), ("b", 1)]

    calls.clear()   # one at a time: the costliest (n x cost) set starts first
    both_running = threading.Barrier(1)
    costly = [ShiftSet("a", n=40), ShiftSet("b", n=40, cost=4.0), ShiftSet("c", n=100)]
    roots["c"] = tmp_path / "c"
    generate_sets(costly, roots, [], workers=1, generate_set=fake_generate)
    assert [name for name, _ in calls] == ["b", "c", "a"]


def test_every_configured_set_composes_with_simgen():
    """The real check of the override names: each set's overrides, after the demo's common
    ones, compose with conf/generate.yaml and build simgen's sampler config. Fails (naming
    the set and key) while simgen lacks an option a set uses."""
    pytest.importorskip("mujoco")
    from simgen.config import ConfigError  # noqa: F401  (simgen's config errors name the key)

    cfg = _demo_config()
    common = list(cfg.generation.common_overrides)
    sets = shift_sets_from_config(OmegaConf.to_container(cfg.shift_suite, resolve=True))
    problems = []
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        for shift in [ShiftSet("train", overrides=tuple(cfg.generation.train.overrides)), *sets]:
            if shift.reuse is not None:
                continue
            try:
                generate_cfg = compose(config_name="generate", overrides=[*common, *shift.overrides])
                _check_sampler_config(generate_cfg)
            except Exception as error:  # collect all, report all
                problems.append(f"{shift.name}: {headline(str(error))}")
    assert not problems, "\n".join(problems)


def _check_sampler_config(generate_cfg) -> None:
    """Build the sampler's typed config sections the way simgen does (no rendering)."""
    import simgen.config as config

    sampler = OmegaConf.to_container(generate_cfg.sampler, resolve=True)
    sections = {"camera": "CameraConfig", "lights": "LightsConfig", "crumple": "CrumpleConfig",
                "render": "RenderConfig"}
    for key, class_name in sections.items():
        cls = getattr(config, class_name, None)
        if cls is not None and key in sampler:
            config.parse_section(cls, sampler[key], key)
