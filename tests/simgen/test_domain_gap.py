"""The domain-gap meter (KID): numerics against a direct reference, input checks, and its
behaviour on rendered images: about zero between two halves of one set, growing with
a controlled shift (colour cast, blur, downscale-and-pad).

The images are the 16 rendered tiles of docs/images/contact_sheet.jpg (a simgen
contact sheet), so the test needs neither GL nor a dataset on disk.
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image, ImageFilter

from simgen import domain_gap

REPO = Path(__file__).resolve().parents[2]
SHEET = REPO / "docs" / "images" / "contact_sheet.jpg"
#: Grid of that sheet (simgen.contact_sheet.write_contact_sheet): 4 x 4 tiles of 220 x 219 px
#: at x = 4 + 224 c, y = 26 + 223 r; the top 14 px of a tile hold its caption.
_TILE = dict(columns=4, rows=4, x0=4, y0=26, dx=224, dy=223, width=220, height=219, caption=14)


def _reference_mmd2(x: np.ndarray, y: np.ndarray) -> float:
    """The unbiased MMD^2 written out term by term, as in Gretton et al. (2012), eq. 3."""
    d = x.shape[1]

    def k(a, b):
        return (float(a @ b) / d + 1.0) ** 3

    n, m = len(x), len(y)
    xx = sum(k(x[i], x[j]) for i in range(n) for j in range(n) if i != j) / (n * (n - 1))
    yy = sum(k(y[i], y[j]) for i in range(m) for j in range(m) if i != j) / (m * (m - 1))
    xy = sum(k(x[i], y[j]) for i in range(n) for j in range(m)) / (n * m)
    return xx + yy - 2.0 * xy


def test_mmd2_matches_the_written_out_estimator():
    rng = np.random.default_rng(0)
    x, y = rng.normal(size=(7, 5)), rng.normal(0.5, 1.0, size=(9, 5))
    assert domain_gap.mmd2_unbiased(x, y) == pytest.approx(_reference_mmd2(x, y), rel=1e-12)
    assert domain_gap.polynomial_kernel(x, y).shape == (7, 9)


def test_kid_from_features_is_unbiased_and_grows_with_a_mean_shift():
    rng = np.random.default_rng(1)
    same = [domain_gap.kid_from_features(rng.normal(size=(40, 16)), rng.normal(size=(40, 16)), subsets=20, seed=s)
            ["full"] for s in range(30)]
    # Unbiased: the values straddle 0 and their mean is within 3 standard errors of it.
    assert min(same) < 0.0 < max(same)
    assert abs(np.mean(same)) < 3 * np.std(same) / np.sqrt(len(same))
    base = rng.normal(size=(60, 16))
    shifted = [domain_gap.kid_from_features(base, rng.normal(size=(60, 16)) + shift, subsets=20)["full"]
               for shift in (0.0, 0.3, 0.6, 1.0)]
    assert shifted == sorted(shifted)


def test_kid_inputs_are_checked():
    with pytest.raises(ValueError, match="at least 4 images"):
        domain_gap.kid_from_features(np.zeros((3, 8)), np.zeros((10, 8)))
    with pytest.raises(ValueError, match="same d"):
        domain_gap.kid_from_features(np.zeros((5, 8)), np.zeros((5, 9)))
    with pytest.raises(ValueError, match="at least 2"):
        domain_gap.mmd2_unbiased(np.zeros((1, 8)), np.zeros((5, 8)))


def test_preprocess_crops_the_centre_square_after_resizing_the_short_side():
    image = np.zeros((40, 80, 3), np.uint8)
    image[:, 20:60] = 255  # the central square after the short side goes 40 -> 64
    out = domain_gap.preprocess(image, image_size=64)
    assert out.shape == (3, 64, 64) and out.dtype == np.float32
    white = (1.0 - np.array(domain_gap.IMAGENET_MEAN)) / np.array(domain_gap.IMAGENET_STD)
    np.testing.assert_allclose(out[:, 32, 32], white, rtol=1e-5)


def test_image_paths_of_a_dataset_and_of_a_photo_folder(vicos_tree, tmp_path):
    from fixtures.vicos_tree import build_vicos_tree

    tree = build_vicos_tree(tmp_path / "with_masks", with_mask=True)
    paths = domain_gap.image_paths(tree.root)
    assert sorted(p.relative_to(tree.root).as_posix() for p in paths) == tree.keys  # masks left out
    photos = tmp_path / "photos" / "kitchen"
    photos.mkdir(parents=True)
    for name in ("b.JPG", "a.png", "notes.txt"):
        (photos / name).write_bytes(b"x")
    assert [p.name for p in domain_gap.image_paths(tmp_path / "photos")] == ["a.png", "b.JPG"]


def test_simgen_imports_without_torch():
    code = ("import sys; sys.modules['torch'] = None; sys.modules['torchvision'] = None\n"
            "import simgen.card, simgen.contact_sheet, simgen.dataset_stats, simgen.domain_gap\n"
            "try:\n    simgen.domain_gap.MobileNetV2Features()\n"
            "except simgen.domain_gap.DomainGapUnavailable as e:\n    print('unavailable:', e)\n")
    result = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr[-2000:]
    assert "unavailable: torch and torchvision are needed" in result.stdout


def _rendered_tiles() -> list[Image.Image]:
    sheet = Image.open(SHEET).convert("RGB")
    t = _TILE
    return [sheet.crop((t["x0"] + c * t["dx"], t["y0"] + r * t["dy"] + t["caption"],
                        t["x0"] + c * t["dx"] + t["width"], t["y0"] + r * t["dy"] + t["height"]))
            for r in range(t["rows"]) for c in range(t["columns"])]


def _random_views(tiles: list[Image.Image], count: int, size: int, rng: np.random.Generator) -> list[Image.Image]:
    """``count`` independent draws: a random tile, a random square crop of it, a random flip.
    Independent draws make the two halves samples of one distribution, which is what
    the unbiased estimator's zero refers to."""
    out = []
    for _ in range(count):
        tile = tiles[int(rng.integers(len(tiles)))]
        side = int(rng.integers(150, 200))
        x, y = int(rng.integers(0, tile.width - side + 1)), int(rng.integers(0, tile.height - side + 1))
        view = tile.crop((x, y, x + side, y + side)).resize((size, size), Image.BICUBIC)
        out.append(view.transpose(Image.FLIP_LEFT_RIGHT) if rng.random() < 0.5 else view)
    return out


def _colour_cast(image: Image.Image, amount: float) -> Image.Image:
    """Blend towards orange: a white balance gone wrong."""
    pixels = np.asarray(image, np.float32) * (1 - amount) + np.array([255.0, 80.0, 0.0]) * amount
    return Image.fromarray(pixels.clip(0, 255).astype(np.uint8))


def _blur(image: Image.Image, amount: float) -> Image.Image:
    return image.filter(ImageFilter.GaussianBlur(8.0 * amount))


def _downscale_and_pad(image: Image.Image, amount: float) -> Image.Image:
    """Shrink the view by ``amount`` and pad with grey: the towel small in the frame."""
    side = max(8, round(image.width * (1 - amount)))
    canvas = Image.new("RGB", image.size, (128, 128, 128))
    canvas.paste(image.resize((side, side), Image.BICUBIC), ((image.width - side) // 2, (image.height - side) // 2))
    return canvas


@pytest.fixture(scope="module")
def features() -> domain_gap.MobileNetV2Features:
    """The real feature network at 128 px (small inputs keep the tests within seconds; the
    card uses 224), built once for this module."""
    try:
        return domain_gap.MobileNetV2Features(image_size=128, batch_size=32)
    except domain_gap.DomainGapUnavailable as exc:
        pytest.skip(f"KID meter unavailable here: {exc}")


def test_features_name_an_unreadable_photo(features, tmp_path):
    from dataset_contract.errors import DatasetError

    good, bad = tmp_path / "good.png", tmp_path / "bad.jpg"
    Image.fromarray(np.full((40, 60, 3), 128, np.uint8)).save(good)
    bad.write_bytes(b"not a jpeg")
    assert features([good, np.zeros((50, 50, 3), np.uint8)]).shape == (2, domain_gap.FEATURE_DIM)
    with pytest.raises(DatasetError, match="bad.jpg: unreadable image"):
        features([good, bad])


@pytest.mark.slow
def test_kid_is_about_zero_between_halves_and_grows_with_the_shift(features):
    size = features.image_size
    started = time.perf_counter()
    views = _random_views(_rendered_tiles(), 64, size, np.random.default_rng(0))
    first, second = features(views[:32]), views[32:]
    halves = domain_gap.kid_from_features(first, features(second))
    assert halves["subset_size"] == 16
    assert halves["low"] <= 0.0 <= halves["high"], halves  # no gap measurable between halves
    amounts = (0.25, 0.5, 0.75)
    for shift in (_colour_cast, _blur, _downscale_and_pad):
        kids = [domain_gap.kid_from_features(first, features([shift(im, a) for im in second])) for a in amounts]
        fulls = [halves["full"], *[k["full"] for k in kids]]
        means = [halves["mean"], *[k["mean"] for k in kids]]
        print(shift.__name__, [round(v, 4) for v in fulls])
        assert fulls == sorted(fulls) and means == sorted(means), (shift.__name__, fulls, means)
        assert kids[-1]["low"] > halves["high"], shift.__name__  # the strongest shift is clearly detected
    print(f"halves mean {halves['mean']:.4f} 90% [{halves['low']:.4f}, {halves['high']:.4f}] "
          f"full {halves['full']:.4f}; {time.perf_counter() - started:.1f} s")
