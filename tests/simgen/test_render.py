"""Off-screen rendering: image types, metric depth, instance ids, sensor effects."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from simgen.camera import look_at
from simgen.config import EffectsConfig
from simgen.effects import apply_camera_effects, kinect_v2_depth
from simgen.render import gl_available
from simgen.sampler import TowelSampler
from simgen.scene import build_scene

GL_OK, GL_REASON = gl_available()
gl = pytest.mark.skipif(not GL_OK, reason=GL_REASON or "no GL")


def _flat_scene(sampler):
    scene = build_scene(sampler.scene_spec(seed=1, index=0))
    flat = scene.cloth.rest - scene.cloth.rest.mean(0)
    flat[:, 2] = scene.spec.towel.radius_m
    scene.cloth.set_positions(scene.data, flat)
    mujoco.mj_forward(scene.model, scene.data)
    return scene


@pytest.mark.gl
@gl
def test_render_gives_rgb_metric_depth_and_instances():
    sampler = TowelSampler(scene={"clutter": {"probability": 0.0}})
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
                                   "cx": 959.5, "cy": 539.5})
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
                                                                jpeg_probability=1.0))
    assert out.shape == rgb.shape and out.dtype == np.uint8
    assert {"exposure_gain", "blur_sigma", "jpeg_quality"} <= set(applied)
    assert not np.array_equal(out, rgb)
    same, none = apply_camera_effects(rgb, rng, EffectsConfig(probability=0.0))
    assert same is rgb and none == {}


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
