"""The camera: drawn and preset intrinsics, the pose distribution, roll, and labels in non-square frames."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest
from hydra import compose, initialize_config_dir
from hydra.utils import instantiate

from simgen.camera import Intrinsics, draw_intrinsics, draw_pose, look_at, project, visible_ground_radius
from simgen.config import CameraConfig, ConfigError, parse_section
from simgen.render import gl_available
from simgen.sampler import TowelSampler
from simgen.scene import TOWEL_INSTANCE, build_scene

CONF = str(Path(__file__).resolve().parents[2] / "conf")
GL_OK, GL_REASON = gl_available()
needs_gl = pytest.mark.skipif(not GL_OK, reason=GL_REASON or "no GL")


def _camera(overrides: list[str]) -> CameraConfig:
    """conf/generate.yaml's camera group with Hydra overrides, as the sampler parses it."""
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        cfg = compose("generate", overrides=overrides)
    return parse_section(CameraConfig, cfg.camera, "camera")


def _square_towel(side: float = 0.3, spacing: float = 0.03) -> np.ndarray:
    """Vertices (N, 3) of a flat square towel centred at the origin, world metres."""
    g = np.arange(-side / 2, side / 2 + 1e-9, spacing)
    x, y = np.meshgrid(g, g)
    return np.stack([x.ravel(), y.ravel(), np.full(x.size, 0.003)], axis=1)


@pytest.mark.parametrize("aspect, size", [("1:1", (512, 512)), ("4:3", (683, 512)), ("16:9", (910, 512))])
def test_drawn_aspects_have_the_short_side_and_the_drawn_field_of_view(aspect, size):
    cfg = CameraConfig(aspect=aspect)
    for seed in range(5):
        intr, draw = draw_intrinsics(np.random.default_rng(seed), cfg)
        assert (intr.width, intr.height) == size and draw["aspect"] == aspect
        assert 55.0 <= draw["hfov_deg"] <= 90.0 and intr.fovx_deg == pytest.approx(draw["hfov_deg"])
        assert intr.fx == intr.fy and (intr.cx, intr.cy) == ((size[0] - 1) / 2, (size[1] - 1) / 2)
    small, draw = draw_intrinsics(np.random.default_rng(0), CameraConfig(aspect=aspect, short_side=256))
    assert small.height == 256 and small.fovx_deg == pytest.approx(draw["hfov_deg"])


def test_aspect_weights_draw_every_aspect_reproducibly():
    cfg = CameraConfig()
    first = [draw_intrinsics(np.random.default_rng(s), cfg)[1]["aspect"] for s in range(300)]
    again = [draw_intrinsics(np.random.default_rng(s), cfg)[1]["aspect"] for s in range(300)]
    assert first == again
    counts = {a: first.count(a) for a in ("1:1", "4:3", "16:9")}
    assert all(70 < c < 130 for c in counts.values()), counts
    only_wide = CameraConfig(aspect_weights={"1:1": 0.0, "4:3": 0.0, "16:9": 1.0})
    assert {draw_intrinsics(np.random.default_rng(s), only_wide)[0].width for s in range(20)} == {910}


@pytest.mark.parametrize("preset, size, fx", [("kinect_v2", (1920, 1080), 1081.372), ("realsense", (1280, 720), 917.3),
                                              ("zed2", (2208, 1242), 1065.0), ("close_square", (512, 512), 618.039)])
def test_presets_give_their_sensor_and_scale_keeping_the_field_of_view(preset, size, fx):
    native, draw = draw_intrinsics(np.random.default_rng(0), _camera([f"camera={preset}"]))
    assert (native.width, native.height, native.fx, native.fy) == (*size, fx, fx) and draw["mode"] == "fixed"
    small, _ = draw_intrinsics(np.random.default_rng(0), _camera([f"camera={preset}", "camera.short_side=256"]))
    assert min(small.width, small.height) == 256
    assert small.fovy_deg == pytest.approx(native.fovy_deg, abs=1e-9)       # the short side scales exactly
    assert small.fovx_deg == pytest.approx(native.fovx_deg, abs=0.2)         # the long side is rounded to pixels
    assert small.cx == (small.width - 1) / 2 and small.cy == (small.height - 1) / 2


def test_kinect_v2_at_short_side_256_is_455x256():
    intr, _ = draw_intrinsics(np.random.default_rng(0), _camera(["camera=kinect_v2", "camera.short_side=256"]))
    assert (intr.width, intr.height) == (455, 256) and intr.fx == pytest.approx(1081.372 * 256 / 1080)


def test_shift_set_overrides_compose():
    """The overrides docs/simgen.md gives for the small-towel and hard-light shift sets."""
    cfg = _camera(["camera.aspect=16:9", "camera.distance_range_m=[1.3,1.6]"])
    points = _square_towel()
    for seed in range(30):
        rng = np.random.default_rng(seed)
        intr, _ = draw_intrinsics(rng, cfg)
        _, draw = draw_pose(rng, points, intr, cfg)
        assert (intr.width, intr.height) == (910, 512) and 1.3 <= draw["distance_m"] <= 1.6
        assert draw["towel_width_fraction"] < 0.3
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        lights = compose("generate", overrides=["lights=sun"]).lights
    assert dict(lights.style_weights) == {"sun": 1.0, "soft": 0.0, "lamps": 0.0}


def test_camera_config_errors_name_the_key():
    with pytest.raises(ConfigError, match=r"camera\.aspect"):
        TowelSampler(camera={"aspect": "wide"})
    with pytest.raises(ConfigError, match=r"camera\.aspect_weights\.16x9"):
        TowelSampler(camera={"aspect_weights": {"16x9": 1.0}})
    with pytest.raises(ConfigError, match=r"camera\.width.*camera\.fx"):
        TowelSampler(camera={"width": 640})
    with pytest.raises(ConfigError, match=r"camera\.cx"):
        TowelSampler(camera={"width": 640, "height": 480, "fx": 500.0, "cx": 300.0})


def test_towel_width_fraction_spans_the_range_and_distance_stays_in_range():
    cfg = CameraConfig()
    fractions, distances = [], []
    for seed in range(300):
        rng = np.random.default_rng(seed)
        side = rng.uniform(0.24, 0.45)
        intr, _ = draw_intrinsics(rng, cfg)
        _, draw = draw_pose(rng, _square_towel(side), intr, cfg)
        assert 0.5 <= draw["distance_m"] <= 1.6 and 45.0 <= draw["elevation_deg"] <= 90.0
        assert abs(draw["roll_deg"]) <= 8.0
        if not draw["fraction_clipped"]:
            assert 0.08 <= draw["target_width_fraction"] <= 0.70
            # the solved distance gives the drawn width under perspective
            assert draw["towel_width_fraction"] == pytest.approx(draw["target_width_fraction"], rel=1e-6)
        fractions.append(draw["towel_width_fraction"])
        distances.append(draw["distance_m"])
    assert min(fractions) < 0.13 and max(fractions) > 0.5      # small towels in wide frames, and close ones
    assert min(distances) < 0.6 and max(distances) > 1.5


def test_close_square_draws_the_original_poses():
    """Without a width fraction the draw order is the original one: jitter, distance, elevation, azimuth."""
    cfg = _camera(["camera=close_square"])
    points = _square_towel()
    pose, draw = draw_pose(np.random.default_rng(4), points, Intrinsics.create(512, 512, 618.039, 618.039, None, None),
                           cfg)
    rng = np.random.default_rng(4)
    aim = np.r_[points[:, :2].mean(0), 0.0] + np.r_[rng.uniform(-0.03, 0.03, 2), 0.0]
    distance, elevation, azimuth = rng.uniform(0.75, 0.85), rng.uniform(70, 90), rng.uniform(0, 360)
    expected = look_at(aim, distance, elevation, azimuth)
    np.testing.assert_allclose(pose.R, expected.R, atol=1e-12)
    np.testing.assert_allclose(pose.t, expected.t, atol=1e-12)
    assert draw["roll_deg"] == 0.0


def test_roll_turns_the_image_about_the_principal_point_exactly():
    intr = Intrinsics.create(910, 512, 455.0, 455.0, None, None)
    target = np.array([0.1, -0.05, 0.0])
    points = target + np.random.default_rng(0).uniform(-0.2, 0.2, (20, 3)) * [1, 1, 0.3]
    level = look_at(target, 1.1, 60.0, 40.0)
    uv0, z0 = project(points, intr, level)
    centre = np.array([intr.cx, intr.cy])
    for roll in (-8.0, 3.0, 8.0):
        rolled = look_at(target, 1.1, 60.0, 40.0, roll)
        assert np.allclose(rolled.R.T @ rolled.R, np.eye(3)) and np.linalg.det(rolled.R) == pytest.approx(1.0)
        uv, z = project(points, intr, rolled)
        np.testing.assert_allclose(project(target[None], intr, rolled)[0][0], centre, atol=1e-9)
        np.testing.assert_allclose(z, z0, atol=1e-12)                     # depth does not change
        c, s = np.cos(np.radians(roll)), np.sin(np.radians(roll))
        turned = (uv0 - centre) @ np.array([[c, -s], [s, c]]) + centre   # the scene turns by -roll in (u, v)
        np.testing.assert_allclose(uv, turned, atol=1e-9)


def test_visible_ground_radius():
    intr = Intrinsics.create(512, 512, 256.0, 256.0, None, None)        # 90 deg
    down = look_at(np.zeros(3), 1.0, 90.0, 0.0)
    assert visible_ground_radius(intr, down, np.zeros(2), 5.0) == pytest.approx(np.sqrt(2), rel=1e-3)
    assert visible_ground_radius(intr, look_at(np.zeros(3), 1.0, 30.0, 0.0), np.zeros(2), 3.0) == 3.0  # horizon


def _flat_scene(sampler: TowelSampler):
    scene = build_scene(sampler.scene_spec(seed=2, index=0))
    flat = scene.cloth.rest - scene.cloth.rest.mean(0)
    flat[:, 2] = scene.spec.towel.radius_m
    scene.cloth.set_positions(scene.data, flat)
    mujoco.mj_forward(scene.model, scene.data)
    return scene


@pytest.mark.gl
@needs_gl
@pytest.mark.parametrize("aspect, roll", [("16:9", 0.0), ("4:3", 7.0), ("16:9", -8.0)])
def test_projected_corners_land_on_the_towel_mask_edge_in_wide_frames(aspect, roll):
    sampler = TowelSampler(towel={"side_range_m": [0.3, 0.3]}, scene={"clutter": {"probability": 0.0}},
                           camera={"aspect": aspect, "hfov_range_deg": [80.0, 80.0]})
    scene = _flat_scene(sampler)
    intr = scene.spec.intrinsics
    assert intr.width > intr.height
    pose = look_at(np.array([0.05, -0.03, 0.0]), 0.9, 60.0, 25.0, roll)
    _, depth, instance = sampler.render_view(scene, pose)
    towel = instance == TOWEL_INSTANCE
    corners = scene.cloth.corner_positions(scene.data)
    uv, z = project(corners, intr, pose)
    centre = project(corners.mean(0)[None], intr, pose)[0][0]
    for (u, v), zc in zip(uv, z):
        inward = (centre - (u, v)) / np.linalg.norm(centre - (u, v))
        inside = np.round([u, v] + 2.0 * inward).astype(int)
        outside = np.round([u, v] - 2.0 * inward).astype(int)
        assert towel[inside[1], inside[0]] and not towel[outside[1], outside[0]]
        assert depth[inside[1], inside[0]] == pytest.approx(zc, abs=0.01)
    sampler.close()


@pytest.mark.slow
@pytest.mark.gl
@needs_gl
@pytest.mark.parametrize("overrides", [[], ["camera=kinect_v2", "camera.short_side=256"]])
def test_generated_labels_sit_on_the_towel_in_non_square_frames(overrides):
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        cfg = compose("generate", overrides=["crumple=flat", "scene=table_only", "camera.aspect=16:9", *overrides])
    sampler = instantiate(cfg.sampler)
    out = sampler.generate(seed=1, index=0)
    again = sampler.generate(seed=1, index=0)
    sampler.close()
    assert out.accepted, out.rejection_reason
    h, w = out.rgb.shape[:2]
    intr = out.meta["camera"]["intrinsics"]
    assert (intr["width"], intr["height"]) == (w, h) and w > h
    np.testing.assert_array_equal(out.rgb, again.rgb)                       # same seed, same image
    assert out.meta["camera"] == again.meta["camera"]
    for corner in out.meta["corners"]:
        if not corner["visible"]:
            continue
        u, v = np.round(corner["pixel"]).astype(int)
        window = out.towel_mask[max(v - 2, 0):v + 3, max(u - 2, 0):u + 3]
        assert window.any() and not window.all()                           # on the mask's edge
    assert out.meta["tags"]["camera_aspect"] == "16:9" and "light_style" in out.meta["tags"]
