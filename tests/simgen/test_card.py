"""Dataset card and contact sheet on the ViCoS-layout fixture (real-dataset structure) and
on a small synthetic-layout dataset whose meta files carry configuration records.

The card must work on any canonical dataset; the generated-data side is covered in
test_runner.py, which runs the card on a dataset written by the real sampler.
"""

from __future__ import annotations

import json
import sys
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from fixtures.vicos_tree import build_vicos_tree
from hydra import compose, initialize_config_dir
from PIL import Image

from dataset_contract.configurations import CONFIGURATION_CLASSES
from dataset_contract.reader import open_dataset
from dataset_contract.writer import rebuild_index, write_sample
from simgen import card, contact_sheet, domain_gap
from simgen.cli_args import positional_to_override
from simgen.dataset_stats import collect_stats, towel_width_fraction, vicos_visible_corner_histogram

CONF_DIR = Path(__file__).resolve().parents[2] / "conf"


def test_stats_match_the_fixture_labels(tmp_path):
    tree = build_vicos_tree(tmp_path / "vicos", with_mask=True)
    stats = collect_stats(open_dataset(tree.root), "vicos")
    assert stats.num_images == len(tree.keys)
    assert Counter(stats.corners_per_image) == Counter(len(p) for p in tree.points.values())
    assert len(stats.angles_deg) == sum(len(p) for p in tree.points.values())
    width, height = tree.image_size
    # The fixture's masks are the central half in each direction.
    assert set(stats.towel_area_px) == {(height // 2) * (width // 2)}
    assert stats.tags["cloth"] == Counter({"big_towel": 8, "cotton_napkin": 8})
    assert stats.images_with_meta == 0 and not stats.corner_status


def test_card_cli_config_on_real_layout_with_compare(vicos_tree, tmp_path):
    other = build_vicos_tree(tmp_path / "other", cloths=("waffle_rag",), seed=3)
    out = tmp_path / "card"
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        cfg = compose("card", overrides=[f"dataset={vicos_tree.root}", f"compare={other.root}", f"out={out}",
                                         "contact_sheet.count=4", "contact_sheet.tile=96", "kid.image_size=64",
                                         "kid.subsets=10"])
    result = card.run(cfg)
    names = [d["name"] for d in result["datasets"]]
    assert names == ["vicos", "other"]
    assert result["datasets"][0]["images"] == 16 and result["datasets"][1]["images"] == 8
    stored = json.loads((out / "card.json").read_text())
    assert stored["datasets"][0]["corners_per_image_histogram"] == result["datasets"][0]["corners_per_image_histogram"]
    text = (out / "card.md").read_text()
    assert "| images | 16 | 8 |" in text
    assert "### cloth" in text and "waffle_rag" in text
    assert "occlusion reasons are not available" in text  # real layout: no meta files
    # No configuration records: the file names' configuration tag, as counts per value only.
    assert "| configuration tag | vicos | other |" in text and "| 0 | 8 (50.0%) | 4 (50.0%) |" in text
    assert result["datasets"][0]["configuration"] is None
    assert "towel width not available" in text
    gap = result["domain_gap"]  # two datasets: the meter compares their images
    assert gap["second"] == "other" and gap["second_kind"] == "dataset"
    assert ("kid" in gap and gap["kid"]["images"] == [16, 8]) or "skipped" in gap
    assert "## Domain gap (KID)" in text
    for png in ["corners_per_image.png", "approach_angle.png", "tag_cloth.png", "contact_sheet_vicos.png",
                "contact_sheet_other.png"]:
        with Image.open(out / png) as im:
            assert im.size[0] > 50 and im.size[1] > 50, png


def test_contact_sheet_draws_visible_corners_where_labelled():
    rgb = np.zeros((100, 200, 3), np.uint8)
    points = np.array([[50.0, 40.0, 30.0, 20.0], [150.0, 60.0, 170.0, 80.0]])
    hidden = [(100.0, 90.0, "occluded_by_clutter"), (-20.0, 50.0, "out_of_frame")]
    tile = contact_sheet.draw_labels(rgb, points, hidden, tile=400)
    pixels = np.asarray(tile)
    assert tile.size == (400, 200)
    for x, y in points[:, :2] * 2:  # scale 2: the dot's centre is the labelled corner
        assert tuple(pixels[int(round(y)), int(round(x))]) == (40, 255, 60)
    red = (pixels[..., 0] > 200) & (pixels[..., 1] < 80)
    assert red[170:190, 190:210].any()  # the cross of the clutter-hidden corner at (100, 90) * 2
    assert red[:, :12].any()  # the out-of-frame corner is clamped to the left border


def test_hidden_corners_read_from_meta():
    meta = {"corners": [{"pixel": [1.0, 2.0], "visible": True, "hidden_reason": None},
                        {"pixel": [3.0, 4.0], "visible": False, "hidden_reason": "self_occluded"}]}
    assert contact_sheet.hidden_corners(meta) == [(3.0, 4.0, "self_occluded")]
    assert contact_sheet.hidden_corners(None) == []


def test_positional_dataset_argument():
    argv = ["card", "/data/x", "compare=/data/y"]
    positional_to_override("dataset", argv)
    assert argv == ["card", "dataset=/data/x", "compare=/data/y"]
    flags = ["card", "--cfg", "job"]
    positional_to_override("dataset", flags)
    assert flags == ["card", "--cfg", "job"]


def test_card_names_a_missing_dataset(tmp_path):
    from dataset_contract.errors import DatasetError

    with pytest.raises(DatasetError, match="nowhere"):
        card.write_card([("x", tmp_path / "nowhere")], tmp_path / "card")


#: The synthetic test set: class -> (samples, visible corners, reached when targeted?).
_CLASSES = {"4_table": (6, 4, True), "2_table": (2, 2, True), "fold_1x": (2, 2, False), "fold_2x": (1, 1, True),
            "2_cloth": (2, 2, True), "2_cloth_2_table": (3, 4, True), "1_table_1_cloth": (3, 2, True),
            "other": (1, 3, False)}
_SIZE = 64  # image width and height, pixels


def _synthetic_dataset(root: Path) -> Path:
    """20 samples in the simgen layout with meta["configuration"], corner supports and a
    towel mask whose bounding box is 8 + 2 i px wide (sample i)."""
    rng = np.random.default_rng(0)
    i = 0
    for name, (count, visible, reached) in _CLASSES.items():
        for _ in range(count):
            points = np.column_stack([rng.uniform(5, 59, (visible, 2)), rng.uniform(5, 59, (visible, 2))])
            mask = np.zeros((_SIZE, _SIZE), bool)
            mask[20:40, 4:4 + 8 + 2 * i] = True
            corners = [{"pixel": points[k, :2].tolist(), "visible": True, "hidden_reason": None,
                        "support": "on_table"} for k in range(visible)]
            corners += [{"pixel": [30.0, 30.0], "visible": False, "hidden_reason": "self_occluded",
                         "support": "covered"} for _ in range(4 - visible)]
            target = name if reached else "2_cloth_1_table"
            meta = {"corners": corners, "tags": {"configuration": name, "crumple_mode": "random"},
                    "configuration": {"class": name, "target": target, "on_table": visible, "on_cloth": 0,
                                      "covered": 4 - visible, "folds": 0, "crumpled": False, "retries": i % 3}}
            rgb = rng.integers(0, 255, (_SIZE, _SIZE, 3), dtype=np.uint8)
            write_sample(root, f"sample_{i:06d}", rgb, points, mask=mask, meta=meta)
            i += 1
    rebuild_index(root, {"generator_version": "test"})
    return root


def test_towel_width_is_the_mask_bounding_box_over_the_frame_width():
    mask = np.zeros((10, 40), bool)
    mask[2, 5] = mask[7, 14] = True
    assert towel_width_fraction(mask) == pytest.approx(10 / 40)
    assert towel_width_fraction(np.zeros((4, 4), bool)) is None


def test_vicos_corner_distribution_from_the_ten_classes():
    hist = vicos_visible_corner_histogram()
    assert hist == pytest.approx({0: 0.0, 1: 0.1, 2: 0.5, 3: 0.1, 4: 0.3})
    assert sum(k * v for k, v in hist.items()) == pytest.approx(2.6)


def test_card_shows_configuration_classes_against_the_targets(tmp_path):
    root = _synthetic_dataset(tmp_path / "synthetic")
    result = card.write_card([("synthetic", root)], tmp_path / "card", sheet_count=4, sheet_tile=64)
    summary = result["datasets"][0]
    conf = summary["configuration"]
    assert conf["images"] == 20
    assert {k: v for k, v in conf["class_counts"].items() if v} == {k: v[0] for k, v in _CLASSES.items()}
    assert conf["class_fractions"]["4_table"] == pytest.approx(0.3)
    checks = conf["class_checks"]
    assert checks["4_table"] == "MISS: above 15%" and checks["2_table"] == "ok" and checks["fold_2x"] == "ok"
    assert checks["3_cloth_1_table"] == "MISS: below 5%" and checks["2_cloth_2_table"] == "ok"  # 15 % is in
    assert "other" not in checks  # not a ViCoS class: counted, not checked
    assert set(conf["classes_missing_target"]) == {n for n in CONFIGURATION_CLASSES if checks[n] != "ok"}
    not_reached = sum(v[0] for v in _CLASSES.values() if not v[2])
    assert (conf["targeted"], conf["reached"]) == (20, 20 - not_reached)
    assert conf["reached_by_target"]["2_cloth_1_table"] == {"targeted": not_reached, "reached": 0}
    assert conf["landed_by_target"]["2_cloth_1_table"] == {"fold_1x": 2, "other": 1}   # where the misses went
    assert conf["balanced_target_weights"] is None   # only 7 of the ten classes were aimed at
    assert conf["retries_mean"] == pytest.approx(np.mean([i % 3 for i in range(20)]))
    expected_widths = np.array([(8 + 2 * i) / _SIZE for i in range(20)])
    for p, value in summary["towel_width_fraction_percentiles"].items():
        assert value == pytest.approx(np.percentile(expected_widths, int(p)))
    assert summary["corner_support_counts"]["covered"] == 4 * 20 - summary["visible_corners"]
    mean = summary["corners_per_image_mean"]
    assert summary["corners_per_image_check"] == ("ok" if 2.3 <= mean <= 3.0 else summary["corners_per_image_check"])
    assert result["domain_gap"] is None  # nothing to compare with
    stored = json.loads((tmp_path / "card" / "card.json").read_text())
    assert stored["datasets"][0]["configuration"]["class_counts"] == conf["class_counts"]
    text = (tmp_path / "card" / "card.md").read_text()
    assert "| `4_table` | 4 on table | 10% | 6 (30.0%) | **MISS: above 15%** | 6/6 (100%) |" in text
    assert "| `fold_1x` | 1x folded (2 visible) | 10% | 2 (10.0%) | ok | - |" in text
    assert "| `other` | none of the ten | 0% | 1 (5.0%) | - | - |" in text
    assert "| class reached == class targeted | 17/20 (85.0%) |" in text
    assert "Aim weights" not in text
    assert "| 4 | 9 (45.0%) | 30% |" in text and "| mean |" in text
    assert "## Towel width in the frame" in text and "| 50th percentile |" in text
    for png in ["configuration_classes.png", "towel_width.png", "corners_per_image.png"]:
        with Image.open(tmp_path / "card" / png) as im:
            assert im.size[0] > 50, png


def _photo_folder(root: Path, count: int = 6) -> Path:
    rng = np.random.default_rng(5)
    (root / "shelf").mkdir(parents=True)
    for i in range(count):
        Image.fromarray(rng.integers(0, 255, (48, 80, 3), dtype=np.uint8)).save(root / "shelf" / f"p{i}.jpg")
    return root


def test_card_compares_with_a_plain_photo_folder(tmp_path):
    root = _synthetic_dataset(tmp_path / "synthetic")
    photos = _photo_folder(tmp_path / "my_room")
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        cfg = compose("card", overrides=[f"dataset={root}", f"compare={photos}", f"out={tmp_path / 'card'}",
                                         "contact_sheet.count=2", "contact_sheet.tile=64", "kid.image_size=64",
                                         "kid.max_images=8", "kid.subsets=10"])
    result = card.run(cfg)
    assert [d["name"] for d in result["datasets"]] == ["synthetic"]  # photos are not a dataset
    gap = result["domain_gap"]
    assert gap["second"] == "my_room" and gap["second_kind"] == "photos"
    text = (tmp_path / "card" / "card.md").read_text()
    try:
        domain_gap.MobileNetV2Features(image_size=64)
    except domain_gap.DomainGapUnavailable:
        assert gap["skipped"] and "KID skipped:" in text
        return
    kid = gap["kid"]
    assert kid["images"] == [8, 6] and kid["subsets"] == 10 and kid["low"] <= kid["mean"] <= kid["high"]
    assert kid["seconds"] > 0 and "| KID, mean over subsets |" in text


def test_card_without_torch_skips_kid_with_a_note(tmp_path, monkeypatch):
    root = _synthetic_dataset(tmp_path / "synthetic")
    photos = _photo_folder(tmp_path / "photos")
    monkeypatch.setitem(sys.modules, "torch", None)  # import torch now raises ImportError
    monkeypatch.setitem(sys.modules, "torchvision", None)
    result = card.write_card([("synthetic", root)], tmp_path / "card", sheet_count=2, sheet_tile=64,
                             photos=("photos", photos))
    assert "torch and torchvision are needed" in result["domain_gap"]["skipped"]
    text = (tmp_path / "card" / "card.md").read_text()
    assert [line for line in text.splitlines() if line.startswith("KID skipped: torch and torchvision")]
    assert "## Configuration classes" in text  # the rest of the card is there


def test_card_names_a_compare_folder_without_images(tmp_path):
    from dataset_contract.errors import DatasetError

    root = _synthetic_dataset(tmp_path / "synthetic")
    (tmp_path / "empty").mkdir()
    with pytest.raises(DatasetError, match="neither a dataset"):
        card.write_card([("synthetic", root)], tmp_path / "card", photos=("empty", tmp_path / "empty"))


def test_contact_sheets_grouped_by_a_tag(tmp_path):
    root = _synthetic_dataset(tmp_path / "synthetic")
    overrides = [f"dataset={root}", "count=3", "tile=64"]
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        grouped = compose("contact_sheet", overrides=[*overrides, "group_by=configuration"])
        default = compose("contact_sheet", overrides=overrides)
    paths = contact_sheet.run(grouped)
    assert sorted(p.name for p in paths) == sorted(f"contact_sheet_configuration={c}.png" for c in _CLASSES)
    with Image.open(root / "contact_sheet_configuration=4_table.png") as im:  # 3 of its 6 samples
        assert im.size == (3 * (64 + 4) + 4, 22 + 64 + 4 + 4)
    with Image.open(root / "contact_sheet_configuration=fold_2x.png") as im:  # its only sample
        assert im.size == (64 + 8, 22 + 64 + 8)
    assert contact_sheet.run(default) == root / "contact_sheet.png"  # default: one sheet, as before
    with pytest.raises(ValueError, match="no sample has that tag; tags in this dataset: configuration"):
        contact_sheet.write_grouped_contact_sheets(open_dataset(root), "lighting", tmp_path / "x.png")
