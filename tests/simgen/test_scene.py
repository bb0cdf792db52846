"""Scene building: every clutter kind compiles, ids map to instances, camera geometry is right."""

from __future__ import annotations

import numpy as np
import pytest

from simgen.camera import Intrinsics, look_at, project
from simgen.config import ConfigError
from simgen.meshes import MESH_KINDS, make_mesh
from simgen.sampler import TowelSampler
from simgen.scene import CLUTTER_KINDS, FIRST_CLUTTER_INSTANCE, TOWEL_INSTANCE, build_scene


@pytest.mark.parametrize("kind", MESH_KINDS)
def test_trimesh_objects_are_closed_enough_and_sized(kind):
    mesh = make_mesh(kind)
    assert mesh.vertices.shape[1] == 3 and mesh.faces.max() < len(mesh.vertices)
    assert 0.03 < mesh.half_height < 0.15 and 0.02 < mesh.radius < 0.08
    assert mesh.texcoords.min() >= 0 and mesh.texcoords.max() <= 1


def test_scene_with_every_clutter_kind_compiles_and_maps_instances():
    kinds = list(CLUTTER_KINDS)
    sampler = TowelSampler(scene={"clutter": {"probability": 1.0, "count_range": [40, 40], "kinds": kinds}})
    spec = sampler.scene_spec(seed=3, index=0)
    assert {o.kind for o in spec.clutter} == set(kinds)
    scene = build_scene(spec)
    m = scene.model
    for k, body in enumerate(scene.clutter_bodies):
        geoms = np.nonzero(m.geom_bodyid == body)[0]
        assert len(geoms) == 1 and scene.geom_instance[geoms[0]] == FIRST_CLUTTER_INSTANCE + k
    assert scene.geom_instance[scene.table_geom] == 0
    assert TOWEL_INSTANCE not in scene.geom_instance  # flexcomp towel has no geoms


def test_ellipsoid_grid_cloth_builds_with_named_corners():
    sampler = TowelSampler(towel={"model": "ellipsoid_grid", "side_range_m": [0.24, 0.24]},
                           textures={"tag_probability": 0.0})   # a corner tag would add towel geoms
    scene = build_scene(sampler.scene_spec(seed=0, index=0))
    nx, ny = scene.cloth.grid
    assert (nx, ny) == (9, 9) and len(scene.cloth.bodies) == 81
    corners = scene.cloth.corner_positions(scene.data)
    np.testing.assert_allclose(np.abs(corners[:, :2]), 0.12, atol=1e-9)
    assert (scene.geom_instance == TOWEL_INSTANCE).sum() == 81


def test_look_at_projects_target_to_principal_point():
    intr = Intrinsics.create(512, 512, 618.039, 618.039, None, None)
    for elevation, azimuth in ((90.0, 0.0), (70.0, 33.0), (80.0, 250.0)):
        pose = look_at(np.array([0.1, -0.05, 0.0]), 0.8, elevation, azimuth)
        assert np.allclose(pose.R.T @ pose.R, np.eye(3)) and np.linalg.det(pose.R) == pytest.approx(1.0)
        uv, z = project(np.array([[0.1, -0.05, 0.0]]), intr, pose)
        np.testing.assert_allclose(uv[0], [255.5, 255.5], atol=1e-9)
        assert z[0] == pytest.approx(0.8)
        assert pose.t[2] == pytest.approx(0.8 * np.sin(np.radians(elevation)))


def test_intrinsics_mujoco_cannot_render_are_refused():
    with pytest.raises(ConfigError, match="camera.fx"):
        Intrinsics.create(512, 512, 600.0, 610.0, None, None)
    with pytest.raises(ConfigError, match="camera.cx"):
        Intrinsics.create(512, 512, 600.0, 600.0, 200.0, None)
    kinect = Intrinsics.create(1920, 1080, 1081.372, 1081.372, 959.5, 539.5)
    assert kinect.fovy_deg == pytest.approx(2 * np.degrees(np.arctan(540 / 1081.372)))
