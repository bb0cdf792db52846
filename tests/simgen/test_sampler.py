"""TowelSampler: determinism, metadata, config errors and rejection of unstable simulations."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hydra import compose, initialize_config_dir
from hydra.errors import HydraException
from hydra.utils import instantiate
from omegaconf.errors import OmegaConfBaseException

from dataset_contract.configurations import CONFIGURATION_CLASSES
from simgen.config import ConfigError
from simgen.outcome import REJECTION_REASONS, SampleOutcome
from simgen.render import gl_available
from simgen.sampler import TowelSampler
from simgen.version import GENERATOR_VERSION

CONF = str(Path(__file__).resolve().parents[2] / "conf")
GL_OK, GL_REASON = gl_available()
gl = [pytest.mark.gl, pytest.mark.skipif(not GL_OK, reason=GL_REASON or "no GL")]

# small towels and a short budget keep these tests quick; same code path as the defaults
QUICK = dict(towel={"side_range_m": [0.24, 0.27]}, crumple={"mode_weights": {"drop": 1.0, "fold": 1.0}},
             scene={"clutter": {"probability": 1.0, "count_range": [1, 2]}})  # clutter phase included


def test_config_typo_names_the_key():
    with pytest.raises(ConfigError, match=r"towel\.frictoin_range.*did you mean 'towel\.friction_range'"):
        TowelSampler(towel={"frictoin_range": [0.1, 0.2]})
    with pytest.raises(ConfigError, match=r"crumple\.physics\.solvr"):
        TowelSampler(crumple={"physics": {"solvr": "CG"}})
    with pytest.raises(ConfigError, match=r"textures\.split"):
        TowelSampler(textures={"split": "validation"})
    with pytest.raises(ConfigError, match=r"camera\.fx"):
        TowelSampler(camera={"fx": "wide"})


def test_config_typo_through_hydra_names_the_key():
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        with pytest.raises((HydraException, OmegaConfBaseException), match="frictoin_range"):
            compose("generate", overrides=["towel.frictoin_range=[0.1,0.2]"])
        cfg = compose("generate", overrides=["+towel.frictoin_range=[0.1,0.2]"])
        with pytest.raises(Exception, match=r"towel\.frictoin_range"):
            instantiate(cfg.sampler)


def test_every_config_group_option_instantiates():
    groups = {"towel": ["flexcomp", "ellipsoid_grid"], "scene": ["table_clutter", "table_only"],
              "crumple": ["mixed", "flat", "folded"],
              "camera": ["default", "close_square", "kinect_v2", "realsense", "zed2"],
              "lights": ["random", "sun", "soft", "lamps"],
              "render": ["default", "sensor_noise"], "preset": ["fast", "quality"]}
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        for group, options in groups.items():
            for option in options:
                sampler = instantiate(compose("generate", overrides=[f"{group}={option}"]).sampler)
                assert isinstance(sampler, TowelSampler)


def test_unknown_rejection_reason_is_refused():
    with pytest.raises(ValueError, match="unknown rejection reason"):
        SampleOutcome.rejected("bored", {}, {})


def test_exploding_simulation_is_rejected_with_a_reason():
    sampler = TowelSampler(towel={"young_range_pa": [1e10, 1e10]}, scene={"clutter": {"probability": 0.0}},
                           crumple={"mode_weights": {"drop": 1.0}, "physics": {"timestep_s": 0.05, "iterations": 2}})
    out = sampler.generate(seed=0, index=0)
    assert not out.accepted
    assert out.rejection_reason in ("nan", "exploded")
    assert out.rgb is None and out.meta["seed"] == 0


@pytest.mark.slow
@pytest.mark.gl
@pytest.mark.skipif(not GL_OK, reason=GL_REASON or "no GL")
def test_same_seed_gives_the_same_sample_and_complete_metadata():
    first = _first_accepted(TowelSampler(**QUICK), seed=7)
    second = _first_accepted(TowelSampler(**QUICK), seed=7)
    for name in ("rgb", "depth_m", "towel_mask", "instance_mask", "points"):
        np.testing.assert_array_equal(getattr(first, name), getattr(second, name), err_msg=name)
    assert json.dumps(first.meta, sort_keys=True) == json.dumps(second.meta, sort_keys=True)
    assert first.meta["clutter"] and "clutter_phase_s" in first.meta["crumple"]

    out = first
    h, w = out.rgb.shape[:2]
    assert out.rgb.dtype == np.uint8 and min(h, w) == 512 and out.rgb.shape == (h, w, 3)  # robot camera
    assert out.depth_m.dtype == np.float32 and out.depth_m.shape == (h, w)
    assert out.towel_mask.dtype == bool and out.instance_mask.dtype == np.uint8
    assert np.array_equal(out.towel_mask, out.instance_mask == 1)
    assert 0.3 < float(np.median(out.depth_m[out.towel_mask])) < 1.7  # 0.5-1.6 m away
    meta = out.meta
    assert meta["camera"]["intrinsics"]["width"] == w and meta["camera"]["intrinsics"]["height"] == h
    assert {"aspect", "hfov_deg", "distance_m", "roll_deg", "towel_width_fraction"} <= set(meta["camera"]["draw"])
    assert meta["tags"]["light_style"] == meta["lights"]["style"] and "zero_depth_fraction" in meta["render"]
    assert meta["generator_version"] == GENERATOR_VERSION and meta["seed"] == 7
    assert set(meta["camera"]["intrinsics"]) == {"fx", "fy", "cx", "cy", "width", "height"}
    assert np.allclose(np.asarray(meta["camera"]["pose"]["R"]) @ np.asarray(meta["camera"]["pose"]["R"]).T,
                       np.eye(3))
    assert len(meta["corners"]) == 4
    for corner in meta["corners"]:
        assert {"position_m", "pixel", "in_frame", "visible", "hidden_reason", "angle_deg"} <= set(corner)
        assert corner["hidden_reason"] in (None, "self_occluded", "occluded_by_clutter", "out_of_frame", "stacked")
        assert corner["visible"] == (corner["hidden_reason"] is None)
    assert len(out.points) == sum(c["visible"] for c in meta["corners"])
    for key in ("size_m", "grid", "mass_kg", "young_pa", "yield_strain", "friction", "model"):
        assert key in meta["towel"]
    assert {"cloth_model", "towel_texture", "table_texture", "crumple_mode", "clutter"} <= set(meta["tags"])
    assert all(isinstance(k, str) and isinstance(v, str) for k, v in meta["tags"].items())
    assert set(out.timing) >= {"build", "simulate", "render", "label"}
    json.dumps(meta)  # JSON-serialisable as it is


def _first_accepted(sampler: TowelSampler, seed: int) -> SampleOutcome:
    with sampler:
        for attempt in range(6):
            out = sampler.generate(seed=seed, index=0, attempt=attempt)
            assert out.accepted or out.rejection_reason in REJECTION_REASONS
            if out.accepted:
                return out
    raise AssertionError("no accepted attempt in 6")


#: Recipes aimed at fold_2x only, on a small towel in a small frame without clutter.
_FOLD_2X_ONLY = {"mode_weights": {"targeted": 1.0},
                 "target_classes": {name: float(name == "fold_2x") for name in CONFIGURATION_CLASSES}}
_SMALL_SCENE = dict(towel={"side_range_m": [0.24, 0.27]}, scene={"clutter": {"probability": 0.0}},
                    camera={"short_side": 96}, views_per_configuration=1)


@pytest.mark.gl
@pytest.mark.skipif(not GL_OK, reason=GL_REASON or "no GL")
def test_reject_missed_class_keeps_only_the_target_classes():
    """crumple.reject_missed_class (the folded-only shift set): a towel that ends outside
    the classes of nonzero weight is rejected as class_missed, never written as another class."""
    crumple = {**_FOLD_2X_ONLY, "max_class_retries": 0}
    args = _SMALL_SCENE
    strict = TowelSampler(crumple={**crumple, "reject_missed_class": True}, **args)
    lenient = TowelSampler(crumple=crumple, **args)
    reasons = []
    for attempt in range(3):
        kept, plain = strict.generate(seed=3, index=0, attempt=attempt), lenient.generate(seed=3, index=0,
                                                                                          attempt=attempt)
        reached = (plain.meta.get("configuration") or {}).get("class")
        reasons.append(kept.rejection_reason)
        if kept.accepted:
            assert kept.meta["configuration"]["class"] == "fold_2x"
        elif plain.accepted:   # the same physics; only the class decides
            assert kept.rejection_reason == "class_missed" and reached != "fold_2x"
    assert "class_missed" in reasons and None in reasons   # seed 3 shows both (other, fold_1x, then fold_2x)


def test_aimed_classes_stay_at_their_shares_in_any_run():
    """target_class is stratified: 60 configurations at ten equal weights aim at each class
    6 +- 1 times, also in a later run of 60 (a shard, a dataset extended with start=), and
    unequal weights get their shares; the seed moves the sequence."""
    uniform = TowelSampler(crumple={"target_classes": {name: 1.0 for name in CONFIGURATION_CLASSES}})
    for start in (0, 60, 1000):
        aimed = [uniform.target_class(7, c) for c in range(start, start + 60)]
        counts = {name: aimed.count(name) for name in CONFIGURATION_CLASSES}
        assert all(5 <= n <= 7 for n in counts.values()), counts
    assert [uniform.target_class(8, c) for c in range(20)] != [uniform.target_class(7, c) for c in range(20)]
    weights = {name: 1.0 for name in CONFIGURATION_CLASSES} | {"1_cloth_1_table_crumpled": 1.8, "fold_2x": 2.2}
    weighted = TowelSampler(crumple={"target_classes": weights})
    aimed = [weighted.target_class(0, c) for c in range(240)]
    for name, weight in weights.items():
        assert abs(aimed.count(name) - 240 * weight / sum(weights.values())) <= 1.5, name
    uniform.close()
    weighted.close()


@pytest.mark.gl
@pytest.mark.skipif(not GL_OK, reason=GL_REASON or "no GL")
def test_class_retries_override_the_retry_budget_of_their_class():
    """crumple.class_retries: seed 3's first fold_2x try misses (see above), so the default
    budget re-plans it, and a budget of 0 for fold_2x keeps that first try; bad entries name
    their key."""
    crumple = {**_FOLD_2X_ONLY, "max_class_retries": 2}
    args = _SMALL_SCENE
    default = TowelSampler(crumple=crumple, **args).generate(seed=3, index=0)
    capped = TowelSampler(crumple={**crumple, "class_retries": {"fold_2x": 0}}, **args).generate(seed=3, index=0)
    assert default.meta["configuration"]["retries"] >= 1
    assert capped.meta["configuration"]["retries"] == 0 and len(capped.meta["configuration"]["tries"]) == 1
    with pytest.raises(ConfigError, match=r"crumple\.class_retries\.fold_3x"):
        TowelSampler(crumple={"class_retries": {"fold_3x": 2}})
    with pytest.raises(ConfigError, match=r"crumple\.class_retries\.fold_2x"):
        TowelSampler(crumple={"class_retries": {"fold_2x": -1}})


@pytest.mark.gl
@pytest.mark.skipif(not GL_OK, reason=GL_REASON or "no GL")
def test_a_waypoint_that_keeps_missing_is_dropped_for_a_fresh_plan():
    """crumple.waypoint_retries: seed 5's first fold_2x try passes the fold_1x waypoint and its
    second fold from there misses. Allowed one miss from a waypoint, the next try re-plans from
    the laid-down towel (a new first fold); allowed more, the tries stay on the kept waypoint."""
    args = _SMALL_SCENE
    crumple = {**_FOLD_2X_ONLY, "max_class_retries": 3}

    def waypoint_tries(retries: int) -> list[bool]:
        sampler = TowelSampler(crumple={**crumple, "waypoint_retries": retries}, **args)
        tries = sampler.generate(seed=5, index=0).meta["configuration"]["tries"]
        sampler.close()
        return [bool(t["from_waypoint"]) for t in tries]

    dropped = waypoint_tries(1)
    assert dropped[:3] == [False, True, False], dropped          # the miss from the waypoint drops it
    assert not any(a and b for a, b in zip(dropped, dropped[1:]))  # never two tries from one waypoint
    kept = waypoint_tries(5)
    assert kept[:3] == [False, True, True], kept
    with pytest.raises(ConfigError, match=r"crumple\.waypoint_retries"):
        TowelSampler(crumple={"waypoint_retries": 0})
