"""Dataset card and contact sheet on the ViCoS-layout fixture (real-dataset structure).

The card must work on any canonical dataset; the generated-data side is covered in
test_runner.py, which runs the card on a dataset written by the real sampler.
"""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from fixtures.vicos_tree import build_vicos_tree
from hydra import compose, initialize_config_dir
from PIL import Image

from dataset_contract.reader import open_dataset
from simgen import card, contact_sheet
from simgen.cli_args import positional_to_override
from simgen.dataset_stats import collect_stats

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
                                         "contact_sheet.count=4", "contact_sheet.tile=96"])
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
