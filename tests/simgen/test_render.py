"""Off-screen rendering: image types, metric depth, instance ids, shadow artefacts, sensor effects."""

from __future__ import annotations

import dataclasses
import importlib.util

import cv2
import mujoco
import numpy as np
import pytest

from simgen.camera import Intrinsics, look_at
from simgen.colour import kelvin_to_rgb
from simgen.config import EffectsConfig
from simgen.effects import apply_camera_effects, apply_gains, kinect_v2_depth, photometric_gains
from simgen.render import gl_available
from simgen.sampler import TowelSampler
from simgen.scene import LightParams, build_scene
from simgen.shadow_artefacts import acne_statistics, shadow_polygon, shadow_ratio

GL_OK, GL_REASON = gl_available()
gl = pytest.mark.skipif(not GL_OK, reason=GL_REASON or "no GL")

#: conf/camera/close_square.yaml: the fixed 512x512 camera with a 45 deg field of view
CLOSE_SQUARE = {"width": 512, "height": 512, "fx": 618.039, "towel_width_fraction_range": None,
                "distance_range_m": [0.75, 0.85], "elevation_range_deg": [70.0, 90.0], "roll_range_deg": [0.0, 0.0]}
#: a wide robot view: 16:9 at short side 512, 80 deg horizontal field of view
WIDE = {"width": 910, "height": 512, "fx": 455.0 / np.tan(np.radians(40.0))}
#: a close one: 4:3, 60 deg
CLOSE = {"width": 683, "height": 512, "fx": 341.5 / np.tan(np.radians(30.0))}
#: (camera, pose): the wide oblique view where MuJoCo's shadow-map edge showed acne fields and
#: stray shadows on the table (docs/simgen.md, Rendering), the light on the far side; and a
#: close view from above, where the map's texels are largest in pixels (staircase edges)
VIEWS = {"wide": (WIDE, (1.2, 55.0, 200.0)), "close": (CLOSE, (0.55, 90.0, 200.0))}


def _flat_scene(sampler, height_m: float | None = None, **spec_changes):
    """The sampler's scene with the towel laid flat, centred, ``height_m`` above the table (default: resting)."""
    spec = sampler.scene_spec(seed=1, index=0)
    scene = build_scene(dataclasses.replace(spec, **spec_changes) if spec_changes else spec)
    flat = scene.cloth.rest - scene.cloth.rest.mean(0)
    flat[:, 2] = scene.spec.towel.radius_m if height_m is None else height_m
    scene.cloth.set_positions(scene.data, flat)
    mujoco.mj_forward(scene.model, scene.data)
    return scene


@pytest.mark.gl
@gl
def test_render_gives_rgb_metric_depth_and_instances():
    sampler = TowelSampler(scene={"clutter": {"probability": 0.0}}, camera=CLOSE_SQUARE)
    scene = _flat_scene(sampler)
    pose = look_at(np.zeros(3), 0.8, 90.0, 0.0)
    rgb, depth, instance = sampler.render_view(scene, pose)
    assert rgb.shape == (512, 512, 3) and rgb.dtype == np.uint8 and rgb.std() > 1
    assert depth.shape == (512, 512) and depth.dtype == np.float32
    assert instance.dtype == np.uint8 and set(np.unique(instance)) == {0, 1}
    # towel centre: the cloth surface is drawn at its radius above the vertices
    r = scene.spec.towel.radius_m
    assert depth[255, 255] == pytest.approx(0.8 - 2 * r, abs=5e-4)
    assert instance[255, 255] == 1
    # table at the image corner (the towel is at most 45 cm wide): metric distance along the axis
    assert instance[2, 2] == 0 and depth[2, 2] == pytest.approx(0.8, abs=5e-4)
    # a second render of the same state is identical (no state leaks between passes)
    rgb2, depth2, instance2 = sampler.render_view(scene, pose)
    np.testing.assert_array_equal(rgb, rgb2)
    np.testing.assert_array_equal(depth, depth2)
    sampler.close()


@pytest.mark.gl
@gl
def test_kinect_resolution_renders_with_its_own_context():
    sampler = TowelSampler(scene={"clutter": {"probability": 0.0}},
                           camera={"width": 1920, "height": 1080, "fx": 1081.372, "fy": 1081.372,
                                   "cx": 959.5, "cy": 539.5, "towel_width_fraction_range": None})
    scene = _flat_scene(sampler)
    rgb, depth, instance = sampler.render_view(scene, look_at(np.zeros(3), 0.8, 90.0, 0.0))
    assert rgb.shape == (1080, 1920, 3) and depth.shape == (1080, 1920)
    ys, xs = np.nonzero(instance == 1)
    assert abs(xs.mean() - 959.5) < 3 and abs(ys.mean() - 539.5) < 3  # centred towel
    sampler.close()


def test_camera_effects_change_only_the_image():
    rng = np.random.default_rng(0)
    rgb = (np.random.default_rng(1).random((64, 64, 3)) * 255).astype(np.uint8)
    out, applied = apply_camera_effects(rgb, rng, EffectsConfig(probability=1.0, blur_probability=1.0,
                                                                jpeg_probability=1.0, exposure_probability=1.0,
                                                                white_balance_probability=1.0))
    assert out.shape == rgb.shape and out.dtype == np.uint8
    assert {"exposure_gain", "white_balance_gains", "blur_sigma", "jpeg_quality"} <= set(applied)
    assert not np.array_equal(out, rgb)
    same, none = apply_camera_effects(rgb, rng, EffectsConfig(probability=0.0, exposure_probability=0.0,
                                                              white_balance_probability=0.0))
    assert same is rgb and none == {}


def test_exposure_and_white_balance_act_on_linear_intensity():
    grey = np.full((4, 4, 3), 128, np.uint8)
    linear = (128 / 255) ** 2.2
    out = apply_gains(grey, np.array([2.0, 1.0, 0.5]))
    expected = [round(255 * min(linear * g, 1.0) ** (1 / 2.2)) for g in (2.0, 1.0, 0.5)]
    np.testing.assert_array_equal(out[0, 0], expected)
    assert out[0, 0, 0] < 255  # a doubled mid grey is not clipped: the gain is on linear light
    np.testing.assert_array_equal(apply_gains(np.full((1, 1, 3), 250, np.uint8), np.full(3, 1.5)), 255)
    # white balance: amber-blue shifts move red and blue in opposite directions, and the draw is reproducible
    cfg = EffectsConfig(exposure_probability=0.0, white_balance_probability=1.0)
    for seed in range(20):
        gains, applied = photometric_gains(np.random.default_rng(seed), cfg)
        assert (gains[0] - 1.0) * (gains[2] - 1.0) <= 0 and 0.8 < gains.min() <= gains.max() < 1.25
        assert applied["white_balance_gains"] == gains.tolist()
        np.testing.assert_array_equal(gains, photometric_gains(np.random.default_rng(seed), cfg)[0])
    # on by default, each with its probability
    drawn = [set(photometric_gains(np.random.default_rng(s), EffectsConfig())[1]) for s in range(400)]
    assert 0.7 < np.mean(["exposure_gain" in d for d in drawn]) < 0.9
    assert 0.5 < np.mean(["white_balance_gains" in d for d in drawn]) < 0.7


def test_kinect_depth_noise_is_mm_scale_with_dropouts_at_edges():
    depth = np.full((64, 64), 0.8, np.float32)
    depth[:, 32:] = 0.75  # a step edge
    noisy = kinect_v2_depth(depth, np.random.default_rng(0))
    valid = noisy > 0
    assert noisy.dtype == np.float32 and 0.9 < valid.mean() < 1.0
    assert not valid[:, 31:33].all()  # flying pixels dropped at the edge
    err = (noisy - depth)[valid]
    assert 0.0005 < err.std() < 0.004
    np.testing.assert_allclose(noisy[valid] * 1000, np.round(noisy[valid] * 1000), atol=1e-3)  # 1 mm steps


def _one_light(kind: str, zenith_deg: float, azimuth_deg: float) -> LightParams:
    """One white light 1 m above the table aimed at the origin (as simgen.sampler places lights)."""
    zen, az = np.radians(zenith_deg), np.radians(azimuth_deg)
    direction = -np.array([np.sin(zen) * np.cos(az), np.sin(zen) * np.sin(az), np.cos(zen)])
    offset = direction[:2] / direction[2]
    return LightParams(kind=kind, kelvin=5000.0, colour=tuple(kelvin_to_rgb(5000.0).tolist()), diffuse=0.8,
                       direction=tuple(direction.tolist()), offset_xy=(float(offset[0]), float(offset[1])),
                       height_m=1.0, cutoff_deg=40.0, castshadow=True)


def _shadow_stats(render: dict, kind: str, zenith_deg: float, view: str = "wide") -> dict[str, float]:
    """Artefact statistics of a flat towel held 5 cm above the table, one light, one of VIEWS."""
    camera, (distance, elevation, azimuth) = VIEWS[view]
    sampler = TowelSampler(towel={"side_range_m": [0.3, 0.3]}, scene={"clutter": {"probability": 0.0}},
                           camera=camera, render=render)
    light = _one_light(kind, zenith_deg, 30.0)
    scene = _flat_scene(sampler, height_m=0.05, lights=[light], ambient=0.1, headlight=0.0)
    pose = look_at(np.zeros(3), distance, elevation, azimuth)
    rgb, _, instance = sampler.render_view(scene, pose)
    scene.model.light_castshadow[0] = 0
    unshadowed, _, _ = sampler.render_view(scene, pose)
    polygon = shadow_polygon(scene.cloth.corner_positions(scene.data), light, scene.model.light_pos[0],
                             scene.spec.intrinsics, pose)
    sampler.close()
    ratio = shadow_ratio(rgb, unshadowed)
    stats = acne_statistics(ratio, polygon, instance == 0)
    # the towel faces the light: any shadow on it, away from its rim, is self-shadowing acne
    inner = cv2.erode((instance == 1).astype(np.uint8), np.ones((7, 7), np.uint8)).astype(bool)
    stats["towel_acne_fraction"] = float((ratio[inner] < 0.9).mean())
    return stats


@pytest.mark.gl
@gl
@pytest.mark.parametrize("kind, zenith, view", [("directional", 20.0, "wide"), ("directional", 45.0, "wide"),
                                                ("spot", 45.0, "wide"), ("directional", 45.0, "close"),
                                                ("spot", 45.0, "close")])
def test_shadows_have_no_acne_and_sharp_edges(kind, zenith, view):
    stats = _shadow_stats({}, kind, zenith, view)
    assert stats["acne_fraction"] < 1e-3, stats        # dotted or stray shadow on lit table
    assert stats["hole_fraction"] < 1e-2, stats        # lit speckles inside the shadow
    assert stats["edge_error_px"] < 1.5, stats         # staircase or misplaced shadow edges
    assert stats["towel_acne_fraction"] < 1e-3, stats  # dotted self-shadow on the lit towel


@pytest.mark.gl
@gl
@pytest.mark.parametrize("kind, render", [("directional", {"shadow_clip": 0.7}), ("spot", {"shadow_scale": 0.6})])
def test_shadow_statistic_catches_the_tight_shadow_map(kind, render):
    """Fixed maps whose edge lies in the wide view (MuJoCo's spot default 0.6; a tight directional map) fail it."""
    stats = _shadow_stats(render, kind, 45.0 if kind == "spot" else 20.0)
    assert stats["acne_fraction"] > 2e-3 or stats["edge_error_px"] > 2.0, stats


@pytest.mark.gl
@gl
def test_zero_depth_fraction_is_recorded():
    """A wide view past the plain table's edge sees the void (depth 0), and meta says how much."""
    sampler = TowelSampler(towel={"side_range_m": [0.3, 0.3]}, scene={"clutter": {"probability": 0.0}},
                           crumple={"mode_weights": {"flat": 1.0}},
                           camera={"aspect": "16:9", "short_side": 256, "hfov_range_deg": [90.0, 90.0],
                                   "elevation_range_deg": [45.0, 45.0], "distance_range_m": [1.6, 1.6],
                                   "towel_width_fraction_range": None})
    out = sampler.generate(seed=0, index=0)
    sampler.close()
    assert out.accepted, out.rejection_reason
    fraction = out.meta["render"]["zero_depth_fraction"]
    assert fraction == pytest.approx(float(np.mean(out.depth_m == 0))) and fraction > 0.05


@pytest.mark.gl
@gl
@pytest.mark.skipif(importlib.util.find_spec("simgen.room") is None,
                    reason="the room scene (simgen.room) is not in yet")
def test_room_leaves_no_pixel_without_depth():
    """With floor and walls around the table, the same wide view has a depth everywhere."""
    sampler = TowelSampler(towel={"side_range_m": [0.3, 0.3]}, scene={"clutter": {"probability": 0.0},
                                                                      "room": {"enabled": True}},
                           crumple={"mode_weights": {"flat": 1.0}},
                           camera={"aspect": "16:9", "short_side": 256, "hfov_range_deg": [90.0, 90.0],
                                   "elevation_range_deg": [45.0, 45.0], "distance_range_m": [1.6, 1.6],
                                   "towel_width_fraction_range": None})
    for index in range(2):
        out = sampler.generate(seed=0, index=index)
        assert out.accepted, out.rejection_reason
        assert out.meta["render"]["zero_depth_fraction"] == 0.0
    sampler.close()


def test_intrinsics_of_the_wide_view():
    intr = Intrinsics.create(WIDE["width"], WIDE["height"], WIDE["fx"], WIDE["fx"], None, None)
    assert intr.fovx_deg == pytest.approx(80.0)
