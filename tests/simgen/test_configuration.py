"""Corner supports and the ViCoS configuration class, on hand-built and on simulated towel states."""

from __future__ import annotations

import numpy as np
import pytest

from dataset_contract.configurations import CONFIGURATION_CLASSES, classify_configuration
from simgen.configuration import classify_state, corner_supports
from simgen.physics import CrumpleSimulation
from simgen.recipes import plan_recipe, recipe_waypoint
from simgen.sampler import TowelSampler
from simgen.scene import build_scene

NX, NY, SPACING = 11, 9, 0.03
GAP = 0.006          # two stacked layers of a 3 mm-radius cloth


def flat_grid() -> np.ndarray:
    ix, iy = np.meshgrid(np.arange(NX), np.arange(NY), indexing="ij")
    return np.stack([ix.ravel() * SPACING, iy.ravel() * SPACING, np.full(NX * NY, 0.003)], 1)


def corner_ids() -> list[int]:
    return [0, (NX - 1) * NY, (NX - 1) * NY + NY - 1, NY - 1]


def fold_over(pos: np.ndarray, point: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """Reflect every vertex on the positive side of the vertical plane (point, normal) onto the rest, one layer up."""
    out = pos.copy()
    side = (pos[:, :2] - point) @ normal
    flap = side > 1e-9
    out[flap, :2] -= 2 * side[flap, None] * normal[None]
    out[flap, 2] += GAP * (1 + (pos[flap, 2] > 0.004))
    return out


def supports(pos: np.ndarray) -> list[str]:
    return corner_supports(pos, (NX, NY), corner_ids())


def test_flat_towel_has_four_corners_on_the_table():
    state = classify_state(flat_grid(), (NX, NY), corner_ids(), ((NX - 1) * SPACING, (NY - 1) * SPACING), folds=0)
    assert state.supports == ("on_table",) * 4
    assert state.name == "4_table" and not state.crumpled
    assert state.footprint == pytest.approx(1.0, abs=0.05)


def test_corner_picked_up_and_laid_on_the_towel_lies_on_cloth():
    pos = flat_grid()
    corner = pos[0, :2]
    diagonal = np.array([1.0, 1.0]) / np.sqrt(2)
    laid = fold_over(pos, corner + 0.1 * diagonal, -diagonal)   # fold line 10 cm in along the diagonal
    assert supports(laid) == ["on_cloth", "on_table", "on_table", "on_table"]
    # a second corner, the opposite one: 2 on cloth, 2 on table
    far = pos[corner_ids()[2], :2]
    both = fold_over(laid, far - 0.1 * diagonal, diagonal)
    assert supports(both) == ["on_cloth", "on_table", "on_cloth", "on_table"]
    state = classify_state(both, (NX, NY), corner_ids(), (0.3, 0.24), folds=0)
    assert state.name == "2_cloth_2_table"


def test_towel_folded_in_half_hides_the_lower_corners_and_is_fold_1x():
    pos = flat_grid()
    half = fold_over(pos, np.array([(NX - 1) * SPACING / 2, 0.0]), np.array([1.0, 0.0]))
    assert supports(half) == ["covered", "on_cloth", "on_cloth", "covered"]
    state = classify_state(half, (NX, NY), corner_ids(), (0.3, 0.24), folds=1)
    assert state.name == "fold_1x"
    assert state.footprint == pytest.approx(0.5, abs=0.08)
    quarter = fold_over(half, np.array([0.0, (NY - 1) * SPACING / 2]), np.array([0.0, 1.0]))
    assert classify_state(quarter, (NX, NY), corner_ids(), (0.3, 0.24), folds=2).name == "fold_2x"


def test_a_wrinkle_next_to_a_corner_is_not_a_second_layer():
    pos = flat_grid()
    pos[1, 2] += 0.01           # the corner's own neighbour bulges up
    assert supports(pos)[0] == "on_table"


def test_classes_follow_the_counts_and_folds():
    assert classify_configuration(4, 0, 0, False) == "4_table"
    assert classify_configuration(1, 1, 0, True) == "1_cloth_1_table_crumpled"
    assert classify_configuration(1, 1, 0, False) == "1_table_1_cloth"
    assert classify_configuration(0, 2, 1, False) == "fold_1x"
    assert classify_configuration(2, 2, 1, False) == "2_cloth_2_table"   # a fold short of half
    assert classify_configuration(1, 0, 2, True) == "fold_2x"
    assert classify_configuration(3, 0, 0, False) == "other"
    with pytest.raises(ValueError):
        classify_configuration(-1, 0, 0, False)


def test_every_class_has_a_recipe():
    rng = np.random.default_rng(0)
    for name in CONFIGURATION_CLASSES:
        steps = plan_recipe(rng, name)
        assert steps and all(1 <= len(step) <= 2 for step in steps)
    with pytest.raises(ValueError, match="unknown configuration class"):
        plan_recipe(rng, "5_table")


def _simulate(steps, seed: int = 1, index: int = 0):
    sampler = TowelSampler(scene={"clutter": {"probability": 0.0}}, crumple={"mode_weights": {"targeted": 1.0}})
    streams = sampler.streams(seed, index)
    scene = build_scene(sampler.scene_spec(seed, index))
    sim = CrumpleSimulation(scene, sampler.crumple)
    rng = streams["crumple"]
    assert sim.lay_down(rng).ok
    result = sim.execute(rng, steps)
    assert result.ok, result.reason
    cloth = scene.cloth
    return classify_state(cloth.positions(scene.data), cloth.grid, [c for c, _, _ in cloth.corner_vertices()],
                          cloth.params.size_m, result.folds), result


@pytest.mark.slow
def test_simulated_corner_laid_on_the_towel_stays_on_cloth():
    state, result = _simulate([[("corner_to_cloth", dict(corner=0))]])
    assert result.actions[0]["primitive"] == "corner_to_cloth"
    assert state.supports[0] == "on_cloth"
    assert state.supports[1:] == ("on_table",) * 3


@pytest.mark.slow
def test_simulated_fold_in_half_is_fold_1x():
    state, result = _simulate([[("fold", dict(axis=0))]])
    assert result.folds == 1
    assert state.name == "fold_1x", state.supports


@pytest.mark.slow
def test_snapshot_restore_replays_the_same_state():
    sampler = TowelSampler(scene={"clutter": {"probability": 0.0}}, crumple={"mode_weights": {"targeted": 1.0}})
    scene = build_scene(sampler.scene_spec(0, 0))
    sim = CrumpleSimulation(scene, sampler.crumple)
    assert sim.lay_down(np.random.default_rng(0)).ok
    saved = sim.snapshot()
    steps = [[("corner_under", dict(corner=1))]]
    sim.execute(np.random.default_rng(5), steps)
    first = scene.cloth.positions(scene.data).copy()
    sim.restore(saved)
    sim.execute(np.random.default_rng(5), steps)
    np.testing.assert_allclose(scene.cloth.positions(scene.data), first, atol=1e-9)


@pytest.mark.slow
def test_a_recipe_waypoint_is_kept_when_passed_and_a_retry_resumes_there():
    """fold_2x passes fold_1x after its first fold: that state is kept, and a retry from it
    runs only the second fold (the sampler's cheaper retry, simgen.recipes.WAYPOINTS)."""
    assert recipe_waypoint("fold_2x") == (1, "fold_1x") and recipe_waypoint("4_table") is None
    sampler = TowelSampler(scene={"clutter": {"probability": 0.0}}, crumple={"mode_weights": {"targeted": 1.0}})
    scene = build_scene(sampler.scene_spec(1, 0))
    sim = CrumpleSimulation(scene, sampler.crumple)
    rng = np.random.default_rng(3)
    assert sim.lay_down(rng).ok
    cloth = scene.cloth
    corners = [c for c, _, _ in cloth.corner_vertices()]
    judged: list[int] = []

    def passed(folds: int) -> bool:
        judged.append(folds)
        return classify_state(cloth.positions(scene.data), cloth.grid, corners, cloth.params.size_m,
                              folds).name == "fold_1x"

    steps = [[("fold", dict(axis=0))], [("fold", dict(axis=1))]]
    saved = sim.snapshot()
    result = sim.execute(rng, steps, waypoint=(1, passed))
    assert judged == [1] and result.folds == 2
    assert result.waypoint is not None, "a fold in half must pass the fold_1x waypoint"
    assert [m["primitive"] for m in result.waypoint["actions"]] == ["fold"] and result.waypoint["folds"] == 1
    sim.restore(result.waypoint["state"])
    at_waypoint = cloth.positions(scene.data).copy()
    assert classify_state(at_waypoint, cloth.grid, corners, cloth.params.size_m, 1).name == "fold_1x"
    resumed = sim.execute(rng, steps[1:])
    assert resumed.folds == 1 and [m["primitive"] for m in resumed.actions] == ["fold"]
    # a waypoint that is not passed keeps nothing
    sim.restore(saved)
    assert sim.execute(rng, steps[:1], waypoint=(1, lambda folds: False)).waypoint is None
