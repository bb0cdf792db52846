"""The room scene: a finite offset table, furniture, hard negatives, a closed room, determinism."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest
from omegaconf import OmegaConf

from simgen.camera import look_at
from simgen.config import ConfigError, SceneConfig, parse_section
from simgen.item_placement import place_items
from simgen.labels import label_corners
from simgen.physics import CrumpleSimulation
from simgen.render import gl_available
from simgen.room import (
    FIRST_ITEM_INSTANCE,
    PARK_Z,
    FootprintRect,
    footprint_distance,
    ring_mesh,
    world_boxes,
)
from simgen.sampler import TowelSampler
from simgen.scene import TOWEL_INSTANCE, build_scene

GL_OK, GL_REASON = gl_available()
gl = pytest.mark.skipif(not GL_OK, reason=GL_REASON or "no GL")
CONF = Path(__file__).resolve().parents[2] / "conf" / "scene"

EVERYTHING = {"chairs": [3, 3], "shelves": [2, 2], "robot_arms": [1, 1], "side_desks": [1, 1],
              "floor_boxes": [2, 2], "floor_cables": [2, 2], "wall_boards": [2, 2], "doors": [1, 1]}
ALL_ITEMS = {"count_range": [8, 8], "kind_weights": {k: 1.0 for k in ("book", "paper", "box", "tray", "tape",
                                                                       "keyboard", "monitor", "cable")}}


def _scene_option(name: str) -> dict:
    """conf/scene/<name>.yaml with its defaults list resolved (room builds on table_clutter)."""
    cfg = OmegaConf.load(CONF / f"{name}.yaml")
    merged = OmegaConf.create({})
    for parent in cfg.pop("defaults", []):
        if parent != "_self_":
            merged = OmegaConf.merge(merged, _scene_option(parent))
    return OmegaConf.to_container(OmegaConf.merge(merged, cfg))


def _room_sampler(**room) -> TowelSampler:
    scene = {"clutter": {"probability": 0.0}, "room": {"enabled": True, **room}}
    return TowelSampler(scene=scene, camera={"width": 640, "height": 360, "fx": 320.0})


def _flat(scene, offset_xy=(0.0, 0.0)):
    """Lay the towel flat at the drop point (plus ``offset_xy``) and update the kinematics."""
    flat = scene.cloth.rest - scene.cloth.rest.mean(0)
    flat[:, :2] += offset_xy
    flat[:, 2] = scene.spec.towel.radius_m
    scene.cloth.set_positions(scene.data, flat)
    mujoco.mj_forward(scene.model, scene.data)
    return scene


def test_room_configs_compose_and_typos_name_the_key():
    for name in ("room", "room_dense"):
        sampler = TowelSampler(scene=_scene_option(name))
        assert sampler.scene.room.enabled
    dense, room = (parse_section(SceneConfig, _scene_option(n), "scene") for n in ("room_dense", "room"))
    assert dense.room.table_length_range_m[1] < room.room.table_length_range_m[1]
    assert dense.room.hard_negatives.count_range[0] > room.room.hard_negatives.count_range[0]
    with pytest.raises(ConfigError, match=r"scene\.room\.furniture\.chiars.*did you mean 'scene\.room\.furniture"
                                          r"\.chairs'"):
        TowelSampler(scene={"room": {"furniture": {"chiars": [1, 2]}}})
    with pytest.raises(ConfigError, match=r"scene\.room\.hard_negatives\.kind_weights\.vase"):
        TowelSampler(scene={"room": {"hard_negatives": {"kind_weights": {"vase": 1.0}}}})
    with pytest.raises(ConfigError, match=r"scene\.room\.wall_distance_range_m"):
        TowelSampler(scene={"room": {"wall_distance_range_m": [1.0, 2.0]}})
    assert not TowelSampler().scene.room.enabled  # the dataclass default stays the plain table


def test_room_compiles_with_every_piece_and_only_the_table_collides():
    sampler = _room_sampler(furniture=EVERYTHING, hard_negatives=ALL_ITEMS)
    spec, draws = sampler._draw_scene(sampler.streams(seed=2, index=0))
    scene = build_scene(spec)
    m = scene.model
    kinds = {p.kind for p in spec.room.furniture}
    assert {"chair", "shelf", "robot_arm", "side_desk", "floor_box", "floor_cable", "wall_board", "door"} <= kinds
    for kind in ALL_ITEMS["kind_weights"]:  # each item kind on its own compiles too
        one = _room_sampler(hard_negatives={"count_range": [2, 2], "kind_weights": {kind: 1.0}})
        only = build_scene(one.scene_spec(seed=2, index=0))
        assert [p.kind for p in only.spec.room.items] == [kind, kind]
        assert set(only.geom_instance) >= {FIRST_ITEM_INSTANCE, FIRST_ITEM_INSTANCE + 1}
    # visual only: apart from the towel (flex) the one colliding geom is the table's plane
    colliding = [g for g in range(m.ngeom) if m.geom_contype[g] or m.geom_conaffinity[g]]
    assert colliding == [scene.table_geom] and m.geom_type[scene.table_geom] == mujoco.mjtGeom.mjGEOM_PLANE
    np.testing.assert_allclose(m.geom_pos[scene.table_geom][:2], spec.table_centre_xy)
    # instance ids: item j -> 100 + j, everything else in the room is background
    for j, body in enumerate(scene.item_bodies):
        assert set(scene.geom_instance[m.geom_bodyid == body]) == {FIRST_ITEM_INSTANCE + j}
    room_geoms = np.isin(m.geom_bodyid, [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, p.name)
                                         for p in spec.room.structure + spec.room.furniture])
    assert room_geoms.sum() > 60 and not scene.geom_instance[room_geoms].any()
    # floor, walls and ceiling cast no shadow (nothing in view lies under them); the table does
    shell = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "room_shell")
    table = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "room_table")
    assert not m.geom_castshadow[m.geom_bodyid == shell].any() and m.geom_castshadow[m.geom_bodyid == table].all()
    # items wait below the floor until placed
    assert (scene.model.body_pos[scene.item_bodies, 2] == PARK_Z).all()
    meta = draws["scene"]
    assert meta["room"] and len(meta["hard_negatives"]) == 8 and len(meta["furniture"]) == len(spec.room.furniture)
    table = meta["table"]
    assert 0.7 <= table["height_m"] <= 0.8 and table["centre_xy_m"] == list(spec.table_centre_xy)


def test_table_holds_the_drop_point_with_a_margin_and_varies():
    sampler = _room_sampler()
    centres, sizes = [], []
    for index in range(30):
        spec = sampler.scene_spec(seed=0, index=index)
        half, centre = np.asarray(spec.table_half_size_m), np.asarray(spec.table_centre_xy)
        margin = 0.5 * np.hypot(*spec.towel.size_m) + sampler.scene.room.towel_edge_margin_m
        assert (np.abs(centre) <= half - margin + 1e-9).all()  # the origin is far enough inside
        assert spec.room.table_height_m == pytest.approx(-spec.room.structure[0].parts[0].pos[2] - 0.05)  # floor slab
        centres.append(centre)
        sizes.append(2 * half)
    centres, sizes = np.array(centres), np.array(sizes)
    assert np.abs(centres).max() > 0.2  # the towel does not always land in the middle
    assert sizes.min() >= 0.6 - 1e-9 and sizes.max() <= 1.8 + 1e-9 and np.ptp(sizes[:, 0]) > 0.4


def test_off_table_uses_the_table_centre():
    sampler = _room_sampler()
    index = next(i for i in range(50) if np.abs(sampler.scene_spec(1, i).table_centre_xy).max() > 0.15)
    scene = build_scene(sampler.scene_spec(1, index))
    sim = CrumpleSimulation(scene, sampler.crumple)
    centre, half = np.asarray(scene.spec.table_centre_xy), np.asarray(scene.spec.table_half_size_m)
    assert not sim._outside_table(np.array([[*(centre + 0.95 * half), 0.0]]))
    assert sim._outside_table(np.array([[*(centre + 1.05 * half), 0.0]]))
    # on an origin-centred table of the same size, but past the offset table's edge
    axis = int(np.argmax(np.abs(centre)))
    point = np.zeros((1, 3))
    point[0, axis] = -np.sign(centre[axis]) * (half[axis] - 0.01)
    assert sim._outside_table(point)


@pytest.mark.slow
def test_towel_lands_on_an_offset_table():
    sampler = TowelSampler(scene={"clutter": {"probability": 0.0}, "room": {"enabled": True}},
                           crumple={"mode_weights": {"drop": 1.0}})
    index = next(i for i in range(50) if np.abs(sampler.scene_spec(4, i).table_centre_xy).max() > 0.15)
    spec = sampler.scene_spec(4, index)
    scene = build_scene(spec)
    sim = CrumpleSimulation(scene, sampler.crumple)
    result = sim.run(sampler.streams(4, index)["crumple"], "drop")
    assert result.ok, result.reason
    pos = scene.cloth.positions(scene.data)
    centre, half = np.asarray(spec.table_centre_xy), np.asarray(spec.table_half_size_m)
    assert (np.abs(pos[:, :2] - centre) < half).all() and pos[:, 2].min() > -0.006


def test_hard_negatives_stay_off_the_towel_and_the_table_edge():
    sampler = _room_sampler(hard_negatives={**ALL_ITEMS, "near_towel_fraction": 0.9})
    cfg = sampler.scene.room.hard_negatives
    placed_total = 0
    for index in range(4):
        streams = sampler.streams(seed=7, index=index)
        spec, _ = sampler._draw_scene(streams)
        scene = _flat(build_scene(spec), offset_xy=(0.05 * index, -0.03 * index))
        report = place_items(streams["room"], scene, cfg)
        towel = scene.cloth.positions(scene.data)[:, :2]
        centre, half = np.asarray(spec.table_centre_xy), np.asarray(spec.table_half_size_m)
        for j, (item, r) in enumerate(zip(spec.room.items, report)):
            assert r["instance"] == FIRST_ITEM_INSTANCE + j
            if not r["placed"]:
                continue
            placed_total += 1
            xy, yaw = np.asarray(r["xy_m"]), np.radians(r["yaw_deg"])
            assert footprint_distance(towel, item, xy, yaw).min() >= cfg.towel_clearance_m - 1e-9
            body = scene.item_bodies[j]
            np.testing.assert_allclose(scene.model.body_pos[body], [*xy, 0.0])
            assert FootprintRect.of_piece(item, xy, yaw).inside(centre - half, centre + half)
    assert placed_total >= 16  # most of the 32 find a spot


def test_tape_ring_mesh_is_closed_and_outward():
    verts, faces = ring_mesh(0.05, 0.035, 0.01, sections=16)
    edges = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    # each face group has its own vertices, so closure is checked on positions
    keyed = np.round(verts[edges], 9).reshape(len(edges), -1)
    _, counts = np.unique(np.sort(keyed.reshape(-1, 2, 3), axis=1).reshape(len(edges), -1), axis=0,
                          return_counts=True)
    assert (counts == 2).all()
    a, b, c = verts[faces[:, 0]], verts[faces[:, 1]], verts[faces[:, 2]]
    volume = np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6
    assert volume == pytest.approx(np.pi * (0.05 ** 2 - 0.035 ** 2) * 0.02, rel=0.05)


def test_room_is_deterministic():
    sampler = _room_sampler(furniture=EVERYTHING, hard_negatives=ALL_ITEMS)
    first = [sampler._draw_scene(sampler.streams(3, 1)) for _ in range(2)]
    assert first[0][1]["scene"] == first[1][1]["scene"]
    models = [build_scene(spec).model for spec, _ in first]
    for field in ("geom_pos", "geom_size", "geom_quat", "mat_rgba", "tex_data", "body_pos"):
        np.testing.assert_array_equal(getattr(models[0], field), getattr(models[1], field))
    other = sampler._draw_scene(sampler.streams(3, 2))[1]["scene"]
    assert other != first[0][1]["scene"]


def test_plain_table_has_no_room():
    sampler = TowelSampler(scene={"clutter": {"probability": 0.0}})
    spec, draws = sampler._draw_scene(sampler.streams(0, 0))
    assert spec.room is None and spec.table_centre_xy == (0.0, 0.0)
    assert draws["scene"] == dict(room=False, table=dict(size_m=[1.5, 1.5], centre_xy_m=[0.0, 0.0],
                                                         thickness_m=0.03), furniture=[], hard_negatives=[])
    scene = build_scene(spec)
    assert scene.model.geom_group[scene.table_geom] == 0 and len(scene.item_bodies) == 0


@pytest.mark.gl
@gl
def test_wide_far_views_never_see_a_void():
    """16:9 with a 90 degree vertical field of view (121 horizontal), 1.6 m away at 45 degrees."""
    sampler = TowelSampler(scene={"clutter": {"probability": 0.0}, "room": {"enabled": True}},
                           camera={"width": 320, "height": 180, "fx": 90.0})
    for index in range(3):
        spec = sampler.scene_spec(seed=11, index=index)
        scene = _flat(build_scene(spec))
        corner = np.r_[np.asarray(spec.table_centre_xy) + np.asarray(spec.table_half_size_m), 0.0]
        for target, azimuth in ((np.zeros(3), 0.0), (np.zeros(3), 135.0), (corner, 250.0)):
            _, depth, _ = sampler.render_view(scene, look_at(target, 1.6, 45.0, azimuth))
            assert (depth > 0).all(), (index, azimuth)
    sampler.close()


@pytest.mark.gl
@gl
def test_hard_negatives_render_with_their_own_ids_and_do_not_occlude():
    sampler = _room_sampler(hard_negatives={**ALL_ITEMS, "kind_weights": {"paper": 1.0, "book": 1.0, "tape": 1.0,
                                                                           "box": 1.0}, "near_towel_fraction": 1.0})
    streams = sampler.streams(seed=5, index=0)
    spec, _ = sampler._draw_scene(streams)
    scene = _flat(build_scene(spec))
    report = place_items(streams["room"], scene, sampler.scene.room.hard_negatives)
    pose = look_at(scene.cloth.positions(scene.data).mean(0) * [1, 1, 0], 1.0, 90.0, 0.0)
    rgb, depth, instance = sampler.render_view(scene, pose)
    placed = {r["instance"] for r in report if r["placed"]}
    assert placed and placed <= set(np.unique(instance).tolist())
    assert TOWEL_INSTANCE in instance
    labels = label_corners(scene, spec.intrinsics, pose, depth, instance, 0.005, 2)
    assert all(lb.visible for lb in labels), [(lb.hidden_reason, lb.ray_hit) for lb in labels]
    sampler.close()


@pytest.mark.gl
@gl
def test_furniture_in_the_cameras_way_is_moved_out_of_the_view():
    sampler = _room_sampler(furniture={**{k: [0, 0] for k in EVERYTHING}, "shelves": [1, 1]},
                            hard_negatives={"count_range": [0, 0]})
    # a tall shelf, so the camera in it is above the table top
    spec = next(s for s in (sampler.scene_spec(9, i) for i in range(40))
                if s.room.furniture and s.room.furniture[0].height() > 1.4)
    scene = _flat(build_scene(spec))
    shelf = spec.room.furniture[0]
    inside = np.asarray(shelf.pos) + [0.0, 0.0, 1.2]  # in the shelf, over the table top
    towel = scene.cloth.positions(scene.data).mean(0)
    offset = inside - towel
    distance = float(np.linalg.norm(offset))
    pose = look_at(towel, distance, float(np.degrees(np.arcsin(offset[2] / distance))),
                   float(np.degrees(np.arctan2(offset[1], offset[0]))))
    np.testing.assert_allclose(pose.t, inside, atol=1e-9)
    _, depth, instance = sampler.render_view(scene, pose)
    assert shelf.name in scene.hidden_from_view and (instance == TOWEL_INSTANCE).any()
    body = mujoco.mj_name2id(scene.model, mujoco.mjtObj.mjOBJ_BODY, shelf.name)
    assert scene.model.body_pos[body, 2] == PARK_Z
    # a view that does not involve it puts it back (unless a light stands in it, which also moves it)
    sampler.render_view(scene, look_at(towel, 0.8, 90.0, 0.0))
    c, h = world_boxes(shelf, np.asarray(shelf.pos), shelf.yaw)
    if not any((np.abs(p - c) <= h + 0.05).all(1).any() for p in scene.model.light_pos):
        assert shelf.name not in scene.hidden_from_view
        assert scene.model.body_pos[body, 2] == pytest.approx(shelf.pos[2])
    sampler.close()


@pytest.mark.gl
@gl
def test_same_seed_same_room_sample():
    """generate() end to end in a room: same (seed, index) -> same images, ids and metadata."""
    sampler = TowelSampler(scene={"room": {"enabled": True, "hard_negatives": {"count_range": [3, 3]}}},
                           crumple={"mode_weights": {"flat": 1.0}})
    first, second = (sampler.generate(seed=6, index=1) for _ in range(2))
    assert first.accepted, first.rejection_reason
    np.testing.assert_array_equal(first.rgb, second.rgb)
    np.testing.assert_array_equal(first.instance_mask, second.instance_mask)
    assert first.meta == second.meta
    assert first.meta["tags"]["room"] == "yes"
    assert first.meta["tags"]["hard_negatives"] == str(sum(h["placed"] for h in first.meta["scene"]["hard_negatives"]))
    sampler.close()
