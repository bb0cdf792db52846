"""Crumpling physics: settling, force-capped grasps, and stability checks."""

from __future__ import annotations

import numpy as np

from simgen.config import CrumpleConfig, parse_section
from simgen.crumple import Grasp, fold_action, initial_pose
from simgen.physics import GRAVITY, CrumpleSimulation
from simgen.sampler import TowelSampler
from simgen.scene import build_scene


def _scene(**towel):
    sampler = TowelSampler(towel={"side_range_m": [0.24, 0.27], **towel}, scene={"clutter": {"probability": 0.0}})
    return sampler, build_scene(sampler.scene_spec(seed=0, index=0))


def test_flat_towel_settles_at_once_and_stays_on_the_table():
    sampler, scene = _scene()
    result = CrumpleSimulation(scene, sampler.crumple, (0.0, 0.0)).run(np.random.default_rng(0), "flat")
    assert result.ok, result.reason
    assert result.sim_time_s < 0.5
    z = scene.cloth.positions(scene.data)[:, 2]
    assert np.all(z > 0.0) and np.all(z < 2 * scene.spec.towel.radius_m)


def test_dropped_towel_lands_from_70_cm_and_settles():
    sampler, scene = _scene()
    cfg = parse_section(CrumpleConfig, {"air_force_count_range": [0, 0]}, "crumple")
    sim = CrumpleSimulation(scene, cfg)
    result = sim.run(np.random.default_rng(1), "drop")
    assert result.start_pose["height_m"] == 0.70
    assert result.ok, result.reason
    assert result.sim_time_s > np.sqrt(2 * 0.6 / GRAVITY)  # it had to fall first
    assert scene.cloth.positions(scene.data)[:, 2].max() < 0.1


def test_grasp_force_never_exceeds_its_cap():
    sampler, scene = _scene()
    cloth = scene.cloth
    start, _ = initial_pose(np.random.default_rng(0), cloth, "flat", sampler.crumple, (0.0, 0.0))
    cloth.set_positions(scene.data, start)
    sim = CrumpleSimulation(scene, sampler.crumple)
    corner = cloth.corner_vertices()[0][0]
    grasp = Grasp("lift", [cloth.patch(corner)], 0.0, 0.5, [np.array([5.0, 0.0, 0.0])], 5.0)  # far target
    cap = sampler.crumple.grasp_force_cap_weights * sim.weight
    for _ in range(60):
        sim._apply_forces(scene.data.time, [], [grasp])
        total = np.linalg.norm(scene.data.xfrc_applied[cloth.bodies, :3].sum(0))
        assert total <= cap * (1 + 1e-9)
        sim._step()
    assert total > 0.5 * cap  # the far target saturates the hand


def test_fold_moves_the_far_edge_across_the_fold_line():
    sampler, scene = _scene()
    cloth = scene.cloth
    flat = cloth.rest - cloth.rest.mean(0)
    grasp = fold_action(np.random.default_rng(0), cloth, flat, axis=0, start=0.0)
    assert len(grasp.patches) == 2 and grasp.kind == "fold_x"
    for patch, move in zip(grasp.patches, grasp.moves):
        assert abs(move[1]) < 1e-9 and abs(move[0]) > 0.1      # across the x axis
        assert np.sign(move[0]) == -np.sign(flat[patch, 0].mean())  # towards the other side


def test_not_settled_within_budget_is_a_rejection_not_an_error():
    sampler, scene = _scene()
    cfg = parse_section(CrumpleConfig, {"settle": {"max_time_s": 0.2}}, "crumple")
    result = CrumpleSimulation(scene, cfg).run(np.random.default_rng(0), "drop")
    assert not result.ok and result.reason == "not_settled"


def test_a_towel_sunk_into_the_table_is_pushed_out_not_rejected():
    """Layers pressing the bottom one 3-9 mm into the table (the soft contact giving way) were
    11 % of the default config's attempts: the final check settles such a state again with
    stiff contacts, and rejects it as before only with the rescue switched off."""
    import mujoco

    def sunk(rescue_s: float):
        sampler, scene = _scene()
        cfg = parse_section(CrumpleConfig, {"settle": {"rescue_max_time_s": rescue_s}}, "crumple")
        sim = CrumpleSimulation(scene, cfg, (0.0, 0.0))
        assert sim.run(np.random.default_rng(0), "flat").ok
        positions = scene.cloth.positions(scene.data).copy()
        positions[:, 2] -= 0.008  # the whole towel 8 mm down: its vertices 5 mm inside the table
        scene.cloth.set_positions(scene.data, positions)
        mujoco.mj_forward(scene.model, scene.data)
        timestep = scene.model.opt.timestep
        reason = sim._final_check()
        assert scene.model.opt.timestep == timestep  # the rescue's settings are undone
        return reason, scene.cloth.positions(scene.data)[:, 2]

    assert sunk(0.0)[0] == "penetration"
    reason, z = sunk(0.6)
    assert reason is None and z.min() > 0.0
