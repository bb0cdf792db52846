"""The training data pipeline: resizing and labels, augmentation randomness, loaders, errors."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from pipeline_helpers import single_thread  # noqa: F401

from dataset_contract import DatasetError, approach_angle
from training.data import EpochSampler, PaperAugmentation, TowelDataset, build_loader, sample_generator
from training.data.transforms import angles_to_original, points_to_network, points_to_original

pytestmark = pytest.mark.usefixtures("single_thread")


def test_items_have_the_configured_size_channels_and_targets(vicos_tree):
    dataset = TowelDataset(vicos_tree.root, split="all", size=(64, 40), channels="rgbd")  # (width, height)
    item = dataset[3]
    assert item["image"].shape == (4, 40, 64)
    assert item["image"].dtype == torch.float32
    assert float(item["image"].min()) >= 0.0 and float(item["image"].max()) <= 1.0
    assert item["targets"]["direction"].shape == (3, 40, 64)
    assert item["targets"]["orientation_mask"].shape == (1, 40, 64)
    assert item["original_shape"] == (54, 96)  # (height, width) of the 96x54 image
    rgb_only = TowelDataset(vicos_tree.root, split="all", size=32, channels="rgb")
    assert rgb_only[0]["image"].shape == (3, 32, 32)


def test_corners_and_angles_follow_the_anisotropic_resize(vicos_tree):
    dataset = TowelDataset(vicos_tree.root, split="all", size=(40, 60), channels="rgb", with_targets=False)
    checked = 0
    for index, sample in enumerate(dataset.samples):
        points = vicos_tree.points[sample.key]
        item = dataset[index]
        sx, sy = 40 / 96, 60 / 54
        expected_xy = (points[:, :2] + 0.5) * [sx, sy] - 0.5
        np.testing.assert_allclose(item["corners"].numpy(), expected_xy, atol=1e-4)
        scaled_rows = points * [sx, sy, sx, sy]
        expected_theta = approach_angle(scaled_rows) if len(points) else np.zeros(0)
        np.testing.assert_allclose(item["angles"].numpy(), expected_theta, atol=1e-5)
        checked += len(points)
    assert checked > 0


def test_mapping_back_to_the_original_image_inverts_the_resize():
    rng = np.random.default_rng(0)
    points = rng.uniform(0, 1000, (20, 2))
    theta = rng.uniform(-np.pi, np.pi, 20)
    original, network = (1080, 1920), (768, 768)
    np.testing.assert_allclose(points_to_original(points_to_network(points, original, network), network, original),
                               points, atol=1e-9)
    rows = np.hstack([np.zeros((20, 2)), -np.column_stack([np.sin(theta), np.cos(theta)])])
    in_network = approach_angle(rows * [768 / 1920, 768 / 1080, 768 / 1920, 768 / 1080])
    np.testing.assert_allclose(np.angle(np.exp(1j * (angles_to_original(in_network, network, original) - theta))),
                               0.0, atol=1e-9)


def test_split_selects_the_papers_training_images(vicos_tree):
    dataset = TowelDataset(vicos_tree.root, split="train", size=32, channels="rgb")
    assert len(dataset) == 4
    assert all(s.tags["background"] == "white_desk" and s.tags["cloth"] == "big_towel" for s in dataset.samples)
    with pytest.raises(DatasetError, match="selects no samples"):
        TowelDataset(vicos_tree.root, split={"name": "none", "include": [{"cloth": ["nothing"]}]}, size=32)


def test_augmentation_differs_across_samples_and_epochs_and_is_reproducible():
    augmentation = PaperAugmentation()
    draws = [augmentation.draw(sample_generator(7, 0, i)) for i in range(200)]
    blurred = [d["blur_sigma"] for d in draws if d["blur_sigma"] is not None]
    jittered = [d for d in draws if d["jitter_order"] is not None]
    assert 60 < len(blurred) < 140 and 60 < len(jittered) < 140  # p = 0.5 each
    assert all(0.5 <= s <= 2.0 for s in blurred) and len(set(blurred)) == len(blurred)
    assert all(0.7 <= d["brightness"] <= 1.3 and -0.3 <= d["hue"] <= 0.3 for d in jittered)
    assert len({d["brightness"] for d in jittered}) == len(jittered)
    assert augmentation.draw(sample_generator(7, 0, 5)) == draws[5]
    assert augmentation.draw(sample_generator(7, 1, 5)) != draws[5]
    assert augmentation.draw(sample_generator(8, 0, 5)) != draws[5]


def test_augmented_items_are_reproducible_and_differ_per_sample(vicos_tree):
    dataset = TowelDataset(vicos_tree.root, split="all", size=32, channels="rgb", augmentation=PaperAugmentation(),
                           seed=3)
    plain = TowelDataset(vicos_tree.root, split="all", size=32, channels="rgb")
    changed = [not torch.equal(dataset[(0, i)]["image"], plain[i]["image"]) for i in range(len(dataset))]
    assert sum(changed) >= 4
    assert torch.equal(dataset[(2, 5)]["image"], dataset[(2, 5)]["image"])
    again = TowelDataset(vicos_tree.root, split="all", size=32, channels="rgb", augmentation=PaperAugmentation(),
                         seed=3)
    assert torch.equal(dataset[(1, 4)]["image"], again[(1, 4)]["image"])


def test_loader_batches_do_not_depend_on_workers_or_the_cache(vicos_tree, tmp_path):
    def batches(num_workers: int, cache: bool) -> list[torch.Tensor]:
        dataset = TowelDataset(vicos_tree.root, split="all", size=(40, 24), channels="rgbd",
                               augmentation=PaperAugmentation(), seed=1,
                               cache_dir=tmp_path / "cache" if cache else None)
        loader, sampler = build_loader(dataset, batch_size=4, shuffle=True, seed=5, num_workers=num_workers)
        out = []
        for epoch in range(2):
            sampler.set_epoch(epoch)
            out += [b["image"] for b in loader]
        return out

    reference = batches(0, cache=False)
    for other in (batches(2, cache=False), batches(0, cache=True)):
        assert len(other) == len(reference)
        for a, b in zip(reference, other):
            torch.testing.assert_close(a, b, atol=2e-3, rtol=0)  # the cache stores depth as float16
    assert not torch.equal(reference[0], reference[len(reference) // 2])  # epochs shuffle differently


def test_sampler_shards_and_skips():
    ranks = [EpochSampler(10, shuffle=True, seed=1, rank=r, world_size=3) for r in range(3)]
    for s in ranks:
        s.set_epoch(4)
    shards = [[i for _, i in s] for s in ranks]
    assert all(len(x) == 4 for x in shards)
    assert set(sum(shards, [])) == set(range(10))
    ranks[0].set_epoch(4, skip=2)
    assert [i for _, i in ranks[0]] == shards[0][2:]
    assert len(ranks[0]) == 2


def test_a_weighted_epoch_draws_in_proportion_and_resumes_exactly():
    """Weights make an epoch num_samples draws with replacement: samples of weight 4 come
    about 4x as often as those of weight 1, the draw is a function of (seed, epoch) alone, a
    mid-epoch skip continues it, and the ranks split one draw."""
    weights = [4.0] * 10 + [1.0] * 90
    sampler = EpochSampler(100, shuffle=True, seed=3, weights=weights)
    counts = np.zeros(100)
    for epoch in range(20):
        sampler.set_epoch(epoch)
        counts += np.bincount([i for _, i in sampler], minlength=100)
    assert counts.sum() == 2000
    assert 3.0 < counts[:10].mean() / counts[10:].mean() < 5.3
    sampler.set_epoch(7)
    draw = [i for _, i in sampler]
    again = EpochSampler(100, shuffle=True, seed=3, weights=weights)
    again.set_epoch(7, skip=40)
    assert [i for _, i in again] == draw[40:]
    ranks = [EpochSampler(100, shuffle=True, seed=3, rank=r, world_size=2, weights=weights) for r in range(2)]
    for r in ranks:
        r.set_epoch(7)
    assert [i for _, i in ranks[0]] == draw[0::2] and [i for _, i in ranks[1]] == draw[1::2]
    with pytest.raises(ValueError, match="3 weights for 100 samples"):
        EpochSampler(100, weights=[1.0, 2.0, 3.0])


def test_sample_weights_by_tag_reach_the_training_loader(vicos_tree):
    dataset = TowelDataset(vicos_tree.root, split="all", size=32, channels="rgb",
                           sample_weights={"configuration": {"1": 3.0}, "clutter": {"yes": 2.0}})
    expected = [(3.0 if s.tags["configuration"] == "1" else 1.0) * (2.0 if s.tags["clutter"] == "yes" else 1.0)
                for s in dataset.samples]
    assert dataset.sampling_weights == expected and max(expected) > 1.0
    _, sampler = build_loader(dataset, batch_size=2, shuffle=True)
    assert sampler.weights.tolist() == expected
    _, ordered = build_loader(dataset, batch_size=2, shuffle=False)   # evaluation order ignores them
    assert ordered.weights is None
    assert TowelDataset(vicos_tree.root, split="all", size=32, channels="rgb").sampling_weights is None
    with pytest.raises(ValueError, match=r"sample_weights\.configuration\.1 must be a number >= 0"):
        TowelDataset(vicos_tree.root, split="all", size=32, channels="rgb",
                     sample_weights={"configuration": {"1": -1.0}})
    by_int_key = TowelDataset(vicos_tree.root, split="all", size=32, channels="rgb",
                              sample_weights={"configuration": {1: 3.0}})   # YAML's `1:` is an int
    assert by_int_key.sampling_weights == [3.0 if s.tags["configuration"] == "1" else 1.0 for s in dataset.samples]
    with pytest.warns(UserWarning, match=r"sample_weights\.configuration\.fold1x: no sample .* weighs nothing"):
        TowelDataset(vicos_tree.root, split="all", size=32, channels="rgb",
                     sample_weights={"configuration": {"fold1x": 2.0}})
    with pytest.raises(ValueError, match="every sample weight 0"):
        TowelDataset(vicos_tree.root, split="all", size=32, channels="rgb", sample_weights={"cloth": {
            value: 0.0 for value in {s.tags["cloth"] for s in dataset.samples}}})


def test_corrupt_image_names_the_file(vicos_tree):
    dataset = TowelDataset(vicos_tree.root, split="all", size=32, channels="rgb")
    dataset.samples[2].rgb_path.write_bytes(b"not a jpeg at all")
    with pytest.raises(DatasetError, match=dataset.samples[2].rgb_path.name):
        dataset[2]


def test_missing_depth_names_the_file_at_construction(vicos_tree):
    victim = sorted(vicos_tree.root.glob("bg=*/cloth=*/depth/*.npy"))[1]
    victim.unlink()
    with pytest.raises(DatasetError, match=victim.name):
        TowelDataset(vicos_tree.root, split="all", size=32, channels="rgbd")
    assert len(TowelDataset(vicos_tree.root, split="all", size=32, channels="rgb")) == 16


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match="channels"):
        TowelDataset("/nonexistent", channels="rgbdx")
    with pytest.raises(DatasetError, match="nonexistent"):
        TowelDataset("/nonexistent")


def test_geometric_augmentation_moves_labels_with_the_pixels(tmp_path):
    """Flip/transpose an image with one bright corner pixel: the label follows the pixel
    and the approach angle turns like the image."""
    from training.data import GeometricAugmentation

    rgb = np.zeros((16, 16, 3), np.uint8)
    rgb[3, 10] = 255  # corner at x=10, y=3
    corners, theta = np.array([[10.0, 3.0]]), np.array([0.3])
    augmentation = GeometricAugmentation()
    for params in ({"hflip": True, "vflip": False, "transpose": False},
                   {"hflip": False, "vflip": True, "transpose": True},
                   {"hflip": True, "vflip": True, "transpose": True}):
        out_rgb, _, out_corners, out_theta = augmentation.apply(rgb, None, corners, theta, params)
        y, x = np.argwhere(out_rgb[..., 0] == 255)[0]
        np.testing.assert_allclose(out_corners[0], [x, y])
        dx, dy = np.sin(0.3), np.cos(0.3)
        if params["hflip"]:
            dx = -dx
        if params["vflip"]:
            dy = -dy
        if params["transpose"]:
            dx, dy = dy, dx
        np.testing.assert_allclose(out_theta[0], np.arctan2(dx, dy))


def test_transposed_crop_without_corners_gives_tensors():
    """A crop can hold no corner; transposing the empty (0, 2) label array must still give a
    tensor (an empty view keeps a negative stride, which torch refuses)."""
    from training.data import GeometricAugmentation

    params = {"hflip": False, "vflip": False, "transpose": True}
    _, _, corners, angles = GeometricAugmentation().apply(np.zeros((8, 8, 3), np.uint8), None, np.zeros((0, 2)),
                                                          np.zeros(0), params)
    assert torch.as_tensor(corners).shape == (0, 2) and torch.as_tensor(angles).shape == (0,)


def test_scale_augmentation_moves_labels_with_the_pixels():
    """Zoom in and out of an image with one bright 3x3 blob: the label lands on the blob's
    centre, the angle is unchanged by an isotropic zoom, and a frame zoomed out below the
    crop sits on a neutral canvas of the crop's size."""
    from training.data import ScaleAugmentation

    rgb = np.zeros((40, 60, 3), np.uint8)
    rgb[19:22, 39:42] = 255  # blob centred on x=40, y=20
    depth = np.full((40, 60), 0.25, np.float32)
    corners, theta = np.array([[40.0, 20.0]]), np.array([0.7])
    zoom = ScaleAugmentation((0.5, 2.0))
    for scale, place in ((2.0, 0.0), (0.5, 0.3), (0.5, 1.0)):
        out_rgb, out_depth, out_corners, out_theta = zoom.apply(
            rgb, depth, corners, theta, {"scale": scale, "place_x": place, "place_y": place}, (32, 32))
        assert out_rgb.shape[:2] == out_depth.shape
        assert out_rgb.shape[0] >= 32 and out_rgb.shape[1] >= 32
        bright = np.argwhere(out_rgb[..., 0] > 200)
        np.testing.assert_allclose(out_corners[0], bright.mean(0)[::-1], atol=0.75)
        np.testing.assert_allclose(out_theta, theta, atol=1e-2)   # rounding the sizes leaves ~1e-3 rad
    # zoomed out to 30x20: a 32x32 canvas, the frame at the canvas's far corner for place 1.0
    assert out_rgb.shape[:2] == (32, 32)
    assert tuple(out_rgb[0, 0]) == ScaleAugmentation.MEAN_RGB and out_depth[0, 0] == pytest.approx(0.25)
    assert tuple(out_rgb[31, 31]) == (0, 0, 0)


def test_scale_augmentation_is_reproducible_and_needs_crops(vicos_tree):
    from training.data import ScaleAugmentation

    zoom = ScaleAugmentation((0.7, 1.4))
    draws = [zoom.draw(sample_generator(0, 0, index, "scale"))["scale"] for index in range(200)]
    assert min(draws) >= 0.7 and max(draws) <= 1.4 and min(draws) < 0.8 and max(draws) > 1.25
    assert zoom.draw(sample_generator(0, 0, 3, "scale")) == zoom.draw(sample_generator(0, 0, 3, "scale"))
    assert ScaleAugmentation((0.7, 1.4), probability=0.0).draw(sample_generator(0, 0, 3, "scale"))["scale"] == 1.0
    dataset = TowelDataset(vicos_tree.root, split="all", size=32, channels="rgbd", resize="short_side", crop=True,
                           scale=zoom, with_targets=True)
    for index in range(len(dataset)):
        item = dataset[(1, index)]
        assert item["image"].shape == (4, 32, 32) and item["targets"]["direction"].shape[-2:] == (32, 32)
        assert torch.equal(item["image"], dataset[(1, index)]["image"])   # a function of (seed, epoch, index)
    with pytest.raises(ValueError, match="scale"):
        TowelDataset(vicos_tree.root, split="all", size=32, channels="rgb", scale=zoom)   # stretch: no crops
    with pytest.raises(ValueError, match="scale_range"):
        ScaleAugmentation((1.4, 0.7))


def test_hue_rotation_and_blur_behave():
    from training.data.augmentation import gaussian_blur, rotate_hue

    image = torch.rand(3, 20, 24)
    grey = torch.full((3, 5, 5), 0.4)
    torch.testing.assert_close(rotate_hue(grey, 0.27), grey, atol=1e-6, rtol=0)  # greys have no hue
    torch.testing.assert_close(rotate_hue(image, 0.0), image, atol=1e-6, rtol=0)
    torch.testing.assert_close(rotate_hue(rotate_hue(image, 0.2), -0.2), image, atol=1e-5, rtol=0)
    red = torch.zeros(3, 1, 1)
    red[0] = 0.8
    assert rotate_hue(red, 1 / 3)[1, 0, 0] > rotate_hue(red, 1 / 3)[0, 0, 0]  # a third of a turn: red -> green
    blurred = gaussian_blur(image, 1.5)
    assert blurred.shape == image.shape and blurred.std() < image.std()
    torch.testing.assert_close(blurred.mean(), image.mean(), atol=0.02, rtol=0)


# -- aspect-preserving resize (data.resize=short_side) ---------------------------------------

FRAMES = {"16:9 full HD": (1080, 1920), "16:9 simgen": (512, 910), "4:3": (768, 1024), "4:3 simgen": (512, 683),
          "portrait 9:16": (1920, 1080)}


@pytest.mark.parametrize("mode", ["stretch", "short_side"])
@pytest.mark.parametrize("original", list(FRAMES.values()), ids=list(FRAMES))
def test_points_and_angles_round_trip_through_both_resize_modes(original, mode):
    """Labels -> network pixels -> back to the original image are exact in both modes, and
    only the aspect-preserving mode leaves the angles (nearly) as the camera saw them."""
    from dataset_contract import approach_point
    from training.data.transforms import network_shape, scale_points_corners

    network = network_shape(original, 256, mode)
    rng = np.random.default_rng(1)
    corners = rng.uniform(0, [original[1] - 1, original[0] - 1], (30, 2))
    theta = rng.uniform(-np.pi, np.pi, 30)
    rows = np.hstack([corners, approach_point(corners, theta)])
    in_network, angles = scale_points_corners(rows, original, network)
    np.testing.assert_allclose(points_to_original(in_network, network, original), corners, atol=1e-9)
    back = angles_to_original(angles, network, original)
    np.testing.assert_allclose(np.angle(np.exp(1j * (back - theta))), 0.0, atol=1e-9)
    turned = np.abs(np.angle(np.exp(1j * (angles - theta))))
    if mode == "short_side":
        assert min(network) == 256 and turned.max() < 0.01  # aspect kept: angles survive the resize
    else:
        assert network == (256, 256)
        if original[0] != original[1]:
            assert turned.max() > 0.1  # squashed: angles turn


def test_short_side_shapes_round_half_up_and_reject_rectangles():
    from training.data.transforms import network_shape

    assert network_shape((512, 910), 256, "short_side") == (256, 455)
    assert network_shape((512, 683), 256, "short_side") == (256, 342)  # 341.5 rounds up
    assert network_shape((1080, 1920), (768, 768), "short_side") == (768, 1365)
    assert network_shape((1920, 1080), 256, "short_side") == (455, 256)
    assert network_shape((300, 300), 256, "short_side") == (256, 256)
    assert network_shape((1080, 1920), (40, 60), "stretch") == (60, 40)  # size (w, h) -> shape (h, w)
    with pytest.raises(ValueError, match="short_side"):
        network_shape((1080, 1920), (60, 40), "short_side")
    with pytest.raises(ValueError, match="data.resize"):
        TowelDataset("/nonexistent", resize="letterbox")


def _marked_frame(root, height: int = 128, width: int = 228) -> list[tuple[float, float, int, float]]:
    """One sample with 2x2 marker blocks (one colour channel each) at known corners; the
    labels' corners sit at the blocks' centres. Returns (x, y, channel, theta) at half
    resolution, where INTER_AREA turns each block into one full-intensity pixel."""
    from dataset_contract import approach_point
    from dataset_contract.writer import rebuild_index, write_sample

    rgb = np.zeros((height, width, 3), np.uint8)
    marks = [(10, 40, 0, 0.0), (210, 80, 1, -np.pi / 2), (120, 20, 2, 2.0)]  # top-left pixel of each block
    rows = []
    for x, y, channel, theta in marks:
        rgb[y:y + 2, x:x + 2, channel] = 255
        corner = np.array([x + 0.5, y + 0.5])
        rows.append([*corner, *approach_point(corner, theta)])
    depth = np.full((height, width), 800.0, np.float32)
    write_sample(root, "00000", rgb, np.array(rows), depth_mm=depth, rgb_suffix=".png")
    rebuild_index(root, {"name": "marked"})
    return [((x + 1) / 2 - 0.5, (y + 1) / 2 - 0.5, channel, theta) for x, y, channel, theta in marks]


def test_short_side_crops_keep_labels_on_their_pixels(tmp_path):
    """A 228x128 frame -> 114x64 (short side 64) -> random 64x64 crops: each corner lands on
    its marker pixel in the crop, or is dropped when the crop leaves it out, and the
    targets are built from the kept corners only."""
    from training.targets import make_targets

    marks = _marked_frame(tmp_path / "marked")
    dataset = TowelDataset(tmp_path / "marked", size=64, resize="short_side", crop=True, channels="rgbd", seed=4)
    kept_counts = set()
    for epoch in range(40):
        item = dataset[(epoch, 0)]
        assert item["image"].shape == (4, 64, 64) and item["network_shape"] == (64, 114)
        x0, y0 = item["crop_offset"]
        assert y0 == 0 and 0 <= x0 <= 114 - 64
        expected = [(x - x0, y, channel, theta) for x, y, channel, theta in marks if -0.5 <= x - x0 < 63.5]
        kept_counts.add(len(expected))
        np.testing.assert_allclose(item["corners"].numpy(), np.array([e[:2] for e in expected]).reshape(-1, 2),
                                   atol=1e-5)
        np.testing.assert_allclose(item["angles"].numpy(), [e[3] for e in expected], atol=1e-5)
        for x, y, channel, _ in expected:
            assert float(item["image"][channel, int(round(y)), int(round(x))]) == 1.0
        reference = make_targets(torch.as_tensor(item["corners"]), torch.as_tensor(item["angles"]), (64, 64))
        for key, value in reference.items():
            torch.testing.assert_close(item["targets"][key], torch.as_tensor(value))
    assert kept_counts >= {1, 2}  # crops that drop corners and crops that keep them both occurred
    assert dataset[(3, 0)]["crop_offset"] == dataset[(3, 0)]["crop_offset"]  # reproducible per (epoch, index)


def test_crop_size_cuts_smaller_windows_from_the_detailed_frame(tmp_path):
    """crop_size below the short side: the frame keeps short side 64 (114x64), the windows
    are 40x40 anywhere in it, and every kept corner still sits on its marker pixel."""
    marks = _marked_frame(tmp_path / "marked")
    dataset = TowelDataset(tmp_path / "marked", size=64, resize="short_side", crop=True, crop_size=40,
                           channels="rgb", seed=4, with_targets=False)
    assert dataset.item_shape(0) == (40, 40)
    offsets = set()
    for epoch in range(40):
        item = dataset[(epoch, 0)]
        assert item["image"].shape == (3, 40, 40) and item["network_shape"] == (64, 114)
        x0, y0 = item["crop_offset"]
        assert 0 <= x0 <= 114 - 40 and 0 <= y0 <= 64 - 40
        offsets.add((x0, y0))
        expected = [(x - x0, y - y0, channel) for x, y, channel, _ in marks
                    if -0.5 <= x - x0 < 39.5 and -0.5 <= y - y0 < 39.5]
        assert len(item["corners"]) == len(expected)
        for x, y, channel in expected:
            assert float(item["image"][channel, int(round(y)), int(round(x))]) == 1.0
    assert len({y for _, y in offsets}) > 1  # windows move vertically too
    whole = TowelDataset(tmp_path / "marked", size=64, resize="short_side", crop=False, crop_size=40, channels="rgb",
                         with_targets=False)
    assert whole[0]["image"].shape == (3, 64, 114)  # without crop the whole frame, as before
    with pytest.raises(ValueError, match="crop_size"):
        TowelDataset(tmp_path / "marked", size=64, resize="short_side", crop=True, crop_size=65, channels="rgb")


def test_short_side_without_crop_gives_whole_frames_batched_by_shape(tmp_path):
    """Validation items are whole frames at their own aspect; batches group equal shapes."""
    from dataset_contract.writer import rebuild_index, write_sample
    from training.data.dataset import shape_batches

    root = tmp_path / "mixed"
    for i, (h, w) in enumerate([(48, 48), (72, 128), (48, 64), (72, 128), (96, 96)]):
        write_sample(root, f"{i:05d}", np.full((h, w, 3), 40, np.uint8), np.array([[w / 2, h / 2, w / 2, 0.0]]),
                     depth_mm=np.full((h, w), 900.0, np.float32), rgb_suffix=".png")
    rebuild_index(root, {"name": "mixed"})
    dataset = TowelDataset(root, size=32, resize="short_side", channels="rgbd", with_targets=False)
    shapes = [tuple(dataset[i]["image"].shape[1:]) for i in range(len(dataset))]
    assert shapes == [(32, 32), (32, 57), (32, 43), (32, 57), (32, 32)]
    assert [dataset.item_shape(i) for i in range(len(dataset))] == shapes
    assert shape_batches(dataset, 2) == [[0, 4], [1, 3], [2]]
    expected = [[(64 + 0.5) * 57 / 128 - 0.5, (36 + 0.5) * 32 / 72 - 0.5]]  # pixel centres, 128x72 -> 57x32
    np.testing.assert_allclose(dataset[1]["corners"].numpy(), expected, atol=1e-6)


def test_cache_of_mixed_aspect_frames_gives_the_uncached_items(tmp_path):
    from dataset_contract.writer import rebuild_index, write_sample

    root = tmp_path / "mixed"
    rng = np.random.default_rng(0)
    for i, (h, w) in enumerate([(48, 48), (72, 128), (48, 64)]):
        write_sample(root, f"{i:05d}", rng.integers(0, 255, (h, w, 3), dtype=np.uint8),
                     np.array([[w / 3, h / 3, 0.0, 0.0]]), depth_mm=rng.uniform(500, 900, (h, w)).astype(np.float32),
                     rgb_suffix=".png")
    rebuild_index(root, {"name": "mixed"})
    args = {"size": 32, "resize": "short_side", "crop": True, "channels": "rgbd", "seed": 2}
    plain = TowelDataset(root, **args)
    cached = TowelDataset(root, cache_dir=tmp_path / "cache", **args)
    again = TowelDataset(root, cache_dir=tmp_path / "cache", **args)  # reads the finished cache
    for epoch in range(3):
        for i in range(3):
            a, b, c = plain[(epoch, i)], cached[(epoch, i)], again[(epoch, i)]
            assert a["crop_offset"] == b["crop_offset"] == c["crop_offset"]
            torch.testing.assert_close(b["image"], a["image"], atol=2e-3, rtol=0)  # depth stored as float16
            torch.testing.assert_close(c["image"], b["image"], atol=0, rtol=0)
            torch.testing.assert_close(b["corners"], a["corners"])


def test_cache_serves_a_regenerated_dataset_its_new_pixels(tmp_path):
    """A dataset written again in place keeps its keys; the cache must notice the new files."""
    from fixtures.shapes import write_shapes_dataset

    root = tmp_path / "shapes"
    args = {"size": 32, "channels": "rgbd", "cache_dir": tmp_path / "cache"}
    write_shapes_dataset(root, count=2, size=32, seed=0)
    before = TowelDataset(root, **args)[0]["image"]
    write_shapes_dataset(root, count=2, size=32, seed=1)
    after = TowelDataset(root, **args)[0]["image"]
    plain = TowelDataset(root, size=32, channels="rgbd")[0]["image"]
    assert not torch.equal(before, after)
    torch.testing.assert_close(after, plain, atol=2e-3, rtol=0)  # depth is cached as float16
