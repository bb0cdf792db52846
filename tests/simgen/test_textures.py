"""Textures: every family and role renders, draws are reproducible, splits are disjoint, tiled
textures have no seam, table texels are small on screen, towels have hems, and the corner tag
leaves the corner labels alone."""

from __future__ import annotations

import hashlib
import importlib.util

import mujoco
import numpy as np
import pytest
from PIL import Image

from simgen.camera import Intrinsics, look_at, project
from simgen.cloth import TowelParams
from simgen.config import ConfigError, PhysicsConfig, TexturesConfig
from simgen.labels import _ray_blocker
from simgen.scene import TOWEL_INSTANCE, SceneSpec, build_scene
from simgen.textures import (
    PHOTO,
    ROLE_FAMILIES,
    SPLIT_BINS,
    TOWEL_FAMILIES,
    TextureSource,
    make_family,
    periodic_noise,
    photo,
    split_integer,
    split_uniform,
    user_images,
    value_noise,
)
from simgen.towel_tag import TowelTag, draw_towel_tag

HAS_PHOTOS = importlib.util.find_spec("skimage") is not None
TILED_ROLES = ("table", "floor", "wall")
ALL_FAMILIES = [(role, f) for role, families in ROLE_FAMILIES.items() for f in families]


def _source(split: str = "train", res: int = 64, **kwargs) -> TextureSource:
    return TextureSource(split, res, {"plain_white": 1.0}, {"wood": 1.0}, room_resolution=res, table_resolution=res,
                         **kwargs)


@pytest.mark.parametrize(("kind", "family"), ALL_FAMILIES)
def test_every_family_makes_a_textured_image(kind, family):
    if family == PHOTO and not HAS_PHOTOS:
        pytest.skip("photo textures need the photo_textures extra (scikit-image)")
    img = make_family(kind, family, np.random.default_rng(0), 96, "all")
    assert img.shape == (96, 96, 3) and img.dtype == np.uint8
    assert img.std() > 0.5  # fibre grain or pattern: never a flat colour
    again = make_family(kind, family, np.random.default_rng(0), 96, "all")
    np.testing.assert_array_equal(img, again)


@pytest.mark.parametrize("role", ["towel", "table", "floor", "wall", "paper", "book"])
def test_every_role_draws_deterministically_at_its_resolution(role):
    source = _source(res=80)
    for seed in range(6):
        name, img = getattr(source, role)(np.random.default_rng(seed))
        assert img.shape == (80, 80, 3) and img.dtype == np.uint8 and img.std() > 0.5
        assert name.split(":")[0] in ROLE_FAMILIES[role]
        np.testing.assert_array_equal(img, getattr(source, role)(np.random.default_rng(seed))[1])
    if role in ("floor", "wall", "paper", "book"):
        assert getattr(source, role)(np.random.default_rng(0), res=48)[1].shape == (48, 48, 3)


def test_train_and_test_draw_from_disjoint_parameter_bins():
    rng = np.random.default_rng(1)
    for split, parity in (("train", 0), ("test", 1)):
        values = np.array([split_uniform(rng, 0.0, 1.0, split) for _ in range(500)])
        bins = np.floor(values * SPLIT_BINS).astype(int)
        assert set(bins % 2) == {parity}
        assert len(set(bins)) == SPLIT_BINS // 2
    values = np.array([split_uniform(rng, 10.0, 20.0, "all") for _ in range(500)])
    assert values.min() >= 10.0 and values.max() < 20.0


def test_whole_number_counts_interleave_between_splits():
    rng = np.random.default_rng(2)
    train = {split_integer(rng, 3, 14, "train") for _ in range(300)}
    test = {split_integer(rng, 3, 14, "test") for _ in range(300)}
    assert train == {3, 5, 7, 9, 11, 13} and test == {4, 6, 8, 10, 12, 14}
    assert {split_integer(rng, 3, 14, "all") for _ in range(300)} == set(range(3, 15))


def test_train_and_test_textures_differ_for_the_same_stream():
    for kind, family in [("towel", "checkered"), ("table", "tablecloth"), ("floor", "floor_tiles")]:
        a = make_family(kind, family, np.random.default_rng(3), 64, "train")
        b = make_family(kind, family, np.random.default_rng(3), 64, "test")
        assert not np.array_equal(a, b)


@pytest.mark.skipif(not HAS_PHOTOS, reason="photo textures need the photo_textures extra (scikit-image)")
def test_photos_are_split_by_file_name():
    files = photo.SURFACE_FILES["floor"] + photo.PRINT_FILES + photo.PAPER_FILES
    train, test = set(photo.available(files, "train")), set(photo.available(files, "test"))
    assert train and test and train.isdisjoint(test) and train | test == set(files)
    for name in train:
        assert hashlib.sha1(name.encode()).digest()[0] % 2 == 0
    source = _source("test", floor_families={PHOTO: 1.0}, book_families={PHOTO: 1.0})
    for seed in range(8):
        for role in ("floor", "book"):
            name, _ = getattr(source, role)(np.random.default_rng(seed))
            assert name.startswith("photo:") and name[6:] in test


def test_photo_family_falls_back_to_procedural_without_the_package(monkeypatch, caplog):
    monkeypatch.setattr(photo, "photo_folder", lambda: None)
    source = _source(floor_families={PHOTO: 2.0, "floor_tiles": 1.0})
    names = {source.floor(np.random.default_rng(s))[0] for s in range(10)}
    assert names == {"floor_tiles"}
    assert make_family("wall", PHOTO, np.random.default_rng(0), 32, "train").shape == (32, 32, 3)
    with pytest.raises(ConfigError, match="textures.floor_families"):
        _source(floor_families={PHOTO: 1.0}).floor(np.random.default_rng(0))


def test_photo_folder_warns_once_when_the_package_is_missing(monkeypatch, caplog):
    photo.photo_folder.cache_clear()
    monkeypatch.setattr(importlib.util, "find_spec", lambda name: None)
    try:
        with caplog.at_level("WARNING"):
            assert photo.photo_folder() is None
        assert "photo_textures" in caplog.text
    finally:
        photo.photo_folder.cache_clear()


def test_unknown_family_names_the_key():
    with pytest.raises(ConfigError, match="textures.wall_families.marble"):
        _source(wall_families={"marble": 1.0})


def _seam_ratio(img: np.ndarray) -> float:
    """Colour step across the wrap boundary over the largest step between neighbouring texel lines inside.

    Both are means along a whole line (row or column), per axis; the worse axis counts. A
    tile that wraps is no worse at its edge than somewhere inside (a grout line, a brick
    joint in a photo), so the ratio stays near or below 1; a seam makes it large.
    """
    a = img.astype(np.float64)
    ratios = []
    for axis in (0, 1):
        other = tuple(i for i in range(a.ndim) if i != axis)
        inside = np.abs(np.diff(a, axis=axis)).mean(axis=other).max()
        wrap = np.abs(np.take(a, 0, axis=axis) - np.take(a, -1, axis=axis)).mean()
        ratios.append(wrap / max(inside, 1e-6))
    return max(ratios)


@pytest.mark.parametrize(("kind", "family"), [(k, f) for k, f in ALL_FAMILIES if k in TILED_ROLES])
def test_tiled_textures_have_no_seam(kind, family):
    if family == PHOTO and not HAS_PHOTOS:
        pytest.skip("photo textures need the photo_textures extra (scikit-image)")
    for seed in range(4):
        img = make_family(kind, family, np.random.default_rng(seed), 256, "all")
        assert _seam_ratio(img) < 1.05, f"{kind}/{family} seed {seed}: seam ratio {_seam_ratio(img):.2f}"


def test_seam_measure_catches_a_texture_that_does_not_tile():
    smooth = (value_noise(np.random.default_rng(0), 256, 4) * 255).astype(np.uint8)[..., None]
    tiled = (periodic_noise(np.random.default_rng(0), 256, 4) * 255).astype(np.uint8)[..., None]
    assert _seam_ratio(smooth) > 3.0 and _seam_ratio(tiled) < 1.05


def _texel_px(texel_m: float, distance_m: float, elevation_deg: float, intr: Intrinsics) -> float:
    """Largest on-screen size (pixels) of a texel lying on the table, over the whole image."""
    pose = look_at(np.zeros(3), distance_m, elevation_deg, 30.0)
    u, v = np.meshgrid(np.arange(0, intr.width, 8.0), np.arange(0, intr.height, 8.0))
    rays = np.stack([(u - intr.cx) / intr.fx, (v - intr.cy) / intr.fy, np.ones_like(u)], -1).reshape(-1, 3)
    rays = rays @ pose.R.T
    s = -pose.t[2] / rays[:, 2]
    points = (pose.t + s[:, None] * rays)[s > 0]
    p0 = project(points, intr, pose)[0]
    return max(np.linalg.norm(project(points + d, intr, pose)[0] - p0, axis=1).max()
               for d in ([texel_m, 0, 0], [0, texel_m, 0]))


def test_table_and_towel_texels_are_at_most_one_and_a_half_pixels_at_the_closest_camera():
    # the default camera (512 px, 45 deg vertical field of view) at its closest and most oblique:
    # 0.75 m, 70 deg elevation; the table repeat is drawn in [0.25, 0.8] m, towel sides up to 0.45 m
    intr = Intrinsics.create(512, 512, 618.039, 618.039, None, None)
    cfg = TexturesConfig()
    assert _texel_px(0.8 / cfg.table_resolution, 0.75, 70.0, intr) <= 1.5
    assert _texel_px(0.45 / cfg.resolution, 0.75, 70.0, intr) <= 1.5
    assert _texel_px(0.8 / 256, 0.75, 70.0, intr) > 2.0  # the old 256 px table: blurry blocks


def test_hems_are_visible_at_the_border_only():
    size = (0.4, 0.3)
    plain = _source(res=256, hem_probability=0.0)
    hemmed = _source(res=256, hem_probability=1.0)
    for family in TOWEL_FAMILIES:
        plain._weights["towel"] = hemmed._weights["towel"] = ([family], np.ones(1))
        _, a, da = plain.towel_with_details(np.random.default_rng(4), size)
        _, b, db = hemmed.towel_with_details(np.random.default_rng(4), size)
        assert da["hem_m"] is None and 0.006 <= db["hem_m"] <= 0.02
        diff = np.abs(a.astype(float) - b.astype(float)).mean(axis=2)
        inner = int(np.ceil((db["hem_m"] + 0.005) / min(size) * 256))
        assert diff[inner:-inner, inner:-inner].max() == 0, family   # nothing changes inside
        # the hem band along the ends (rows) always has the full width
        band = int(0.005 / size[1] * 256)
        assert diff[:band].mean() > 4.0 and diff[-band:].mean() > 4.0, family


def test_logos_are_printed_when_asked():
    plain = _source(res=256)
    logo = _source(res=256, logo_probability=1.0)
    _, a, da = plain.towel_with_details(np.random.default_rng(5), (0.4, 0.4))
    _, b, db = logo.towel_with_details(np.random.default_rng(5), (0.4, 0.4))
    assert not da["logo"] and db["logo"]
    assert (np.abs(a.astype(int) - b.astype(int)).max(axis=2) > 40).sum() > 30


def test_user_image_folder_is_split_by_name(tmp_path):
    for i in range(12):
        Image.fromarray(np.full((8, 8, 3), i * 20, np.uint8)).save(tmp_path / f"img_{i}.png")
    (tmp_path / "notes.txt").write_text("not an image")
    train, test = user_images(tmp_path, "train"), user_images(tmp_path, "test")
    assert set(train).isdisjoint(test) and len(train) + len(test) == 12
    source = TextureSource("train", 32, {"plain_white": 1.0}, {"wood": 1.0}, str(tmp_path), 1.0)
    name, img = source.towel(np.random.default_rng(0))
    assert name.startswith("user:") and img.shape == (32, 32, 3)
    assert any(p.name == name[5:] for p in train)


def test_missing_user_folder_names_the_key(tmp_path):
    with pytest.raises(FileNotFoundError, match="textures.user_image_dir"):
        user_images(tmp_path / "nope", "train")


# ----------------------------------------------------------------------------- corner tag
def _tag_scene(model: str, tag: TowelTag | None):
    p = TowelParams(model=model, size_m=(0.3, 0.24), grid=(11, 9), mass_kg=0.05, young_pa=1e4, thickness_m=0.002,
                    poisson=0.2, damping=0.01, yield_strain=0.2, friction=0.8, radius_m=0.003, selfcollide="none",
                    air_damping_per_s=1.0, element_thickness_m=0.003, tendon_stiffness=1.0, tendon_damping=0.1)
    tex = np.full((16, 16, 3), 200, np.uint8)
    spec = SceneSpec(towel=p, towel_texture=tex, table_texture=tex, table_texture_repeat_m=0.5,
                     table_half_size_m=(0.75, 0.75), table_thickness_m=0.03, table_friction=0.8, clutter=[], lights=[],
                     ambient=0.3, headlight=0.3, intrinsics=Intrinsics.create(64, 64, 77.0, 77.0, None, None),
                     physics=PhysicsConfig(), shadow_size=256, multisamples=0, shadow_clip=1.0, towel_tag=tag)
    scene = build_scene(spec)
    flat = scene.cloth.rest.copy()
    flat[:, 2] = 0.004
    scene.cloth.set_positions(scene.data, flat)
    mujoco.mj_forward(scene.model, scene.data)
    return scene


@pytest.mark.parametrize("model", ["flexcomp", "ellipsoid_grid"])
@pytest.mark.parametrize("kind", ["loop", "label"])
def test_corner_tag_is_towel_massless_and_never_hides_its_own_corner(model, kind):
    corner = 2
    tag = TowelTag(kind=kind, corner=corner, length_m=0.05, width_m=0.012, rgba=(1.0, 1.0, 1.0, 1.0))
    bare, tagged = _tag_scene(model, None), _tag_scene(model, tag)
    m = tagged.model
    tag_geoms = [g for g in range(m.ngeom) if m.geom(g).name.startswith("towel_tag")]
    assert tag_geoms and all(m.geom_contype[g] == 0 and m.geom_conaffinity[g] == 0 for g in tag_geoms)
    assert all(tagged.geom_instance[g] == TOWEL_INSTANCE for g in tag_geoms)
    np.testing.assert_allclose(m.body_mass, bare.model.body_mass)
    vertex = tagged.cloth.corner_vertices()[corner][0]
    assert {int(m.geom_bodyid[g]) for g in tag_geoms} == {int(tagged.cloth.bodies[vertex])}
    # a low camera beyond the corner, looking back along the tag at it: the ray crosses the tag
    corners = tagged.cloth.corner_positions(tagged.data)
    out = corners[corner, :2] / np.linalg.norm(corners[corner, :2])
    target = corners[corner] + (np.r_[out, 0.0] * 0.01 if kind == "loop" else np.zeros(3))
    for height in (0.003, 0.02, 0.3):
        cam = target + np.r_[out * 0.3, height]
        geom = np.full(1, -1, np.int32)
        mujoco.mj_ray(m, tagged.data, cam, (corners[corner] - cam) / np.linalg.norm(corners[corner] - cam), None,
                      True, -1, geom)
        for c in range(4):
            tol = 0.003 if model == "flexcomp" else 0.004
            vert = tagged.cloth.corner_vertices()[c][0]
            with_tag = _ray_blocker(tagged, cam, corners[c], tol, int(vert))
            assert with_tag == _ray_blocker(bare, cam, corners[c], tol, int(vert)) or c != corner
        if height == 0.003 and kind == "loop":
            assert geom[0] in tag_geoms   # the ray does meet the tag first, and the label test ignores it


def test_tags_are_drawn_on_a_fraction_of_towels():
    rng = np.random.default_rng(7)
    tags = [draw_towel_tag(rng, 0.35) for _ in range(400)]
    share = np.mean([t is not None for t in tags])
    assert 0.28 < share < 0.42
    kinds = {t.kind for t in tags if t}
    assert kinds == {"loop", "label"} and all(0 <= t.corner < 4 for t in tags if t)
    assert set(tags[0].as_meta() if tags[0] else {"kind": 0}) >= {"kind"}
