"""Corner labels: analytic pixels and angles of a flat towel, and each hidden-corner reason."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from dataset_contract.angles import approach_angle
from simgen.camera import look_at
from simgen.labels import CornerLabel, corner_angle, hide_stacked
from simgen.render import gl_available
from simgen.sampler import TowelSampler
from simgen.scene import build_scene

GL_OK, GL_REASON = gl_available()

SIDE = 0.30          # towel side (m): 11 x 11 vertices at 3 cm
HEIGHT = 0.8         # camera height above the table (m), looking straight down
F = 618.039          # default focal length (px)
C = 255.5            # principal point of a 512 x 512 image


def flat_sampler(**overrides) -> TowelSampler:
    """A sampler whose towel lies flat, centred, axis-aligned, seen from straight above."""
    args = dict(
        towel={"side_range_m": [SIDE, SIDE]},
        scene={"clutter": {"probability": 0.0}},
        textures={"tag_probability": 0.0},   # a hanging loop would stick out of the towel's outline
        crumple={"mode_weights": {"flat": 1.0}, "drop_xy_jitter_m": 0.0},
        camera={"width": 512, "height": 512, "fx": F, "towel_width_fraction_range": None, "roll_range_deg": [0, 0],
                "elevation_range_deg": [90.0, 90.0], "azimuth_range_deg": [0.0, 0.0],
                "distance_range_m": [HEIGHT, HEIGHT], "target_jitter_m": 0.0},
        yaw_range_deg=(0.0, 0.0),
    )
    args.update(overrides)
    return TowelSampler(**args)


def expected_pixel(x: float, y: float, z: float) -> tuple[float, float]:
    # azimuth 0, straight down: image right = world +y, image down = world +x
    depth = HEIGHT - z
    return C + F * y / depth, C + F * x / depth


def test_image_bisector_angle_follows_the_vicos_convention():
    # corner at the origin, edges along +x and +y in the image: outward is (-1, -1)
    theta, source, opening = corner_angle(np.zeros(2), np.array([10.0, 0.0]), np.array([0.0, 10.0]))
    assert source == "image_bisector"
    assert opening == pytest.approx(90.0)
    assert np.degrees(theta) == pytest.approx(45.0)  # atan2(x1 - x2, y1 - y2) with (x2, y2) = (-1, -1)
    assert approach_angle(np.array([0.0, 0.0, -1.0, -1.0])) == pytest.approx(theta)


def test_degenerate_corner_falls_back_to_projected_3d_bisector():
    theta, source, _ = corner_angle(np.zeros(2), np.array([10.0, 0.0]), np.array([10.0, 0.1]),
                                    bisector_3d_px=np.array([0.0, 5.0]))
    assert source == "projected_3d_bisector"
    assert np.degrees(theta) == pytest.approx(180.0)


@pytest.mark.gl
@pytest.mark.skipif(not GL_OK, reason=GL_REASON or "no GL")
@pytest.mark.parametrize("cloth", ["flexcomp", "ellipsoid_grid"])
def test_flat_towel_corners_land_on_analytic_pixels(cloth):
    towel = {"side_range_m": [SIDE, SIDE], "model": cloth}
    if cloth == "ellipsoid_grid":
        towel.update(timestep_s=0.002, contact_solref=[0.004, 1.0])  # as conf/towel/ellipsoid_grid.yaml
    with flat_sampler(towel=towel) as sampler:
        out = sampler.generate(seed=0, index=0)
    assert out.accepted, out.rejection_reason
    corners = out.meta["corners"]
    half = SIDE / 2
    world = [(-half, -half), (half, -half), (half, half), (-half, half)]   # grid corners 0..3
    expected_deg = [45.0, 135.0, -135.0, -45.0]
    for corner, (x, y), angle in zip(corners, world, expected_deg):
        z = corner["position_m"][2]
        assert 0.0 < z < 0.005  # resting on the table at its radius / element half-height
        u, v = expected_pixel(x, y, z)
        assert corner["visible"] and corner["hidden_reason"] is None
        assert abs(corner["pixel"][0] - u) < 1.0 and abs(corner["pixel"][1] - v) < 1.0
        d = (corner["angle_deg"] - angle + 180.0) % 360.0 - 180.0
        assert abs(d) < 2.0
    assert out.points.shape == (4, 4)
    np.testing.assert_allclose(np.degrees(approach_angle(out.points)), expected_deg, atol=2.0)
    if cloth != "flexcomp":
        return  # the ellipsoid skin is inflated by its own thickness; the mask check is for the flex
    # the rendered towel mask agrees with the projected corners
    ys, xs = np.nonzero(out.towel_mask)
    u_min, v_min = expected_pixel(-half, -half, 0.003)
    u_max, v_max = expected_pixel(half, half, 0.003)
    assert abs(xs.min() - u_min) <= 1.5 and abs(xs.max() - u_max) <= 1.5
    assert abs(ys.min() - v_min) <= 1.5 and abs(ys.max() - v_max) <= 1.5


def _flat_scene(sampler: TowelSampler):
    scene = build_scene(sampler.scene_spec(seed=0, index=0))
    flat = scene.cloth.rest - scene.cloth.rest.mean(0)
    flat[:, 2] = scene.spec.towel.radius_m
    scene.cloth.set_positions(scene.data, flat)
    mujoco.mj_forward(scene.model, scene.data)
    return scene, flat


@pytest.mark.gl
@pytest.mark.skipif(not GL_OK, reason=GL_REASON or "no GL")
def test_corner_under_a_fold_is_self_occluded():
    sampler = flat_sampler()
    scene, flat = _flat_scene(sampler)
    # fold the +x part over the fold line x = -0.03: it covers the -x corners from above
    fold_x, r = -0.03, scene.spec.towel.radius_m
    folded = flat.copy()
    over = flat[:, 0] > fold_x + 1e-6
    folded[over, 0] = 2 * fold_x - flat[over, 0]
    folded[over, 2] = 3 * r   # a second layer lies one cloth thickness (2 radii) higher
    scene.cloth.set_positions(scene.data, folded)
    pose = look_at(np.zeros(3), HEIGHT, 90.0, 0.0)
    rgb, depth, instance = sampler.render_view(scene, pose)
    labels = sampler.label(scene, pose, depth, instance)
    by_index = {lb.index: lb for lb in labels}
    for hidden in (0, 3):      # grid ix = 0, under the folded layer
        assert not by_index[hidden].visible
        assert by_index[hidden].hidden_reason == "self_occluded"
    for shown in (1, 2):       # the folded-over corners, on top
        assert by_index[shown].visible, by_index[shown]
    sampler.close()


@pytest.mark.gl
@pytest.mark.skipif(not GL_OK, reason=GL_REASON or "no GL")
def test_corner_under_a_box_is_occluded_by_clutter_and_out_of_frame_is_reported():
    sampler = flat_sampler(scene={"clutter": {"probability": 1.0, "count_range": [1, 1], "kinds": ["box"],
                                              "scale_range": [1.2, 1.2]}})
    scene, flat = _flat_scene(sampler)
    box = scene.spec.clutter[0]
    corner0 = flat[0]
    scene.place_clutter(0, np.array([corner0[0], corner0[1], 2 * scene.spec.towel.radius_m + box.size[2]]),
                        np.array([1.0, 0, 0, 0]))
    pose = look_at(np.zeros(3), HEIGHT, 90.0, 0.0)
    rgb, depth, instance = sampler.render_view(scene, pose)
    labels = sampler.label(scene, pose, depth, instance)
    assert labels[0].hidden_reason == "occluded_by_clutter" and not labels[0].visible
    assert all(lb.visible for lb in labels[1:])
    assert (instance == 2).any()  # the box has its own instance id

    # aim the camera away so that corner 2 (+x, +y) leaves the image
    pose = look_at(np.array([-0.25, -0.25, 0.0]), HEIGHT, 90.0, 0.0)
    rgb, depth, instance = sampler.render_view(scene, pose)
    labels = sampler.label(scene, pose, depth, instance)
    assert labels[2].hidden_reason == "out_of_frame" and not labels[2].in_frame
    sampler.close()


def _label(index: int, pixel: tuple[float, float], depth_m: float, visible: bool = True) -> CornerLabel:
    return CornerLabel(index=index, vertex=index, position_m=np.zeros(3), pixel=np.array(pixel), depth_m=depth_m,
                       in_frame=True, visible=visible, hidden_reason=None if visible else "self_occluded",
                       theta=0.0, angle_source="image_bisector", opening_deg=90.0, ray_hit="none")


def test_stacked_corners_keep_one_label_the_corner_nearest_the_camera():
    # a fold's lower corner 3 px under the upper one, a third corner stacked on both, a lone fourth
    labels = [_label(0, (100.0, 100.0), 0.95), _label(1, (102.0, 102.0), 0.90), _label(2, (104.0, 99.0), 0.97),
              _label(3, (140.0, 100.0), 0.99)]
    out = hide_stacked(labels, min_separation_px=7.7)
    assert [lb.visible for lb in out] == [False, True, False, True]
    assert [lb.hidden_reason for lb in out] == ["stacked", None, "stacked", None]
    assert [lb.index for lb in out] == [0, 1, 2, 3]   # order and the other fields unchanged
    # a hidden corner never hides another, and corners far enough apart all stay
    spaced = [_label(0, (100.0, 100.0), 0.9, visible=False), _label(1, (103.0, 100.0), 0.95),
              _label(2, (111.0, 100.0), 0.95)]
    assert [lb.visible for lb in hide_stacked(spaced, 7.7)] == [False, True, True]
