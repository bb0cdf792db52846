"""Procedural textures: every family renders, draws are reproducible, and splits are disjoint."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from simgen.textures import (
    SPLIT_BINS,
    TABLE_FAMILIES,
    TOWEL_FAMILIES,
    TextureSource,
    make_family,
    split_uniform,
    user_images,
)


@pytest.mark.parametrize(("kind", "family"), [("towel", f) for f in TOWEL_FAMILIES] +
                         [("table", f) for f in TABLE_FAMILIES])
def test_every_family_makes_a_textured_image(kind, family):
    img = make_family(kind, family, np.random.default_rng(0), 64, "train")
    assert img.shape == (64, 64, 3) and img.dtype == np.uint8
    assert img.std() > 0.5  # fibre grain or pattern: never a flat colour
    again = make_family(kind, family, np.random.default_rng(0), 64, "train")
    np.testing.assert_array_equal(img, again)


def test_train_and_test_draw_from_disjoint_parameter_bins():
    rng = np.random.default_rng(1)
    for split, parity in (("train", 0), ("test", 1)):
        values = np.array([split_uniform(rng, 0.0, 1.0, split) for _ in range(500)])
        bins = np.floor(values * SPLIT_BINS).astype(int)
        assert set(bins % 2) == {parity}
        assert len(set(bins)) == SPLIT_BINS // 2
    values = np.array([split_uniform(rng, 10.0, 20.0, "all") for _ in range(500)])
    assert values.min() >= 10.0 and values.max() < 20.0


def test_train_and_test_textures_differ_for_the_same_stream():
    a = make_family("towel", "checkered", np.random.default_rng(3), 64, "train")
    b = make_family("towel", "checkered", np.random.default_rng(3), 64, "test")
    assert not np.array_equal(a, b)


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


@pytest.mark.parametrize("role", ["floor", "wall", "paper", "book"])
def test_room_roles_generate_deterministically(role):
    source = TextureSource("train", 128, {"plain_white": 1.0}, {"wood": 1.0})
    seen = set()
    for seed in range(12):
        name, img = getattr(source, role)(np.random.default_rng(seed))
        assert img.shape == (128, 128, 3) and img.dtype == np.uint8 and img.std() > 0.5
        _, again = getattr(source, role)(np.random.default_rng(seed))
        np.testing.assert_array_equal(img, again)
        seen.add(name)
    assert len(seen) >= 1
