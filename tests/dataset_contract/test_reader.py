"""The reader on the ViCoS-layout fixture: keys, tags, depth, splits, predictions."""

from __future__ import annotations

import json

import numpy as np
import pytest

from dataset_contract import DatasetError, ImagePrediction, open_dataset, read_predictions, write_predictions
from dataset_contract.reader import load_depth_mm, normalise_depth, valid_depth
from dataset_contract.split_config import load_split, split_from_config
from dataset_contract.splits import filter_samples
from dataset_contract.tags import parse_tags


def test_tags_from_the_real_naming():
    tags = parse_tags("bg=white_desk/cloth=big_towel/rgb/image_0000_view3_ls5_camera0.jpg")
    assert tags == {"background": "white_desk", "cloth": "big_towel", "configuration": "1", "clutter": "yes",
                    "lighting": "5"}
    tags = parse_tags("bg=poster/cloth=linen_rag/rgb/image_0123_view18_ls0_camera0.jpg")
    assert (tags["configuration"], tags["clutter"], tags["lighting"]) == ("9", "no", "0")
    assert parse_tags("rgb/sample_000001.png") == {}


def test_per_background_annotations_are_keyed_from_the_root(vicos_tree):
    ds = open_dataset(vicos_tree.root)
    assert [s.key for s in ds] == vicos_tree.keys
    assert ds[0].key.startswith("bg=festive_tablecloth/cloth=big_towel/rgb/image_0000_view0_ls1_camera0")
    for s in ds:
        np.testing.assert_array_equal(s.points, vicos_tree.points[s.key])
        assert s.rgb_path.is_file() and s.depth_path.is_file()
        assert s.tags["background"] in ("white_desk", "festive_tablecloth")
    assert any(len(s.points) == 0 for s in ds)


def test_root_annotations_give_the_same_dataset(vicos_tree, vicos_tree_root_annotations):
    a, b = open_dataset(vicos_tree.root), open_dataset(vicos_tree_root_annotations.root)
    assert [s.key for s in a] == [s.key for s in b]
    assert all(np.array_equal(x.points, y.points) for x, y in zip(a, b))


def test_depth_in_millimetres_with_invalid_readings(vicos_tree):
    sample = open_dataset(vicos_tree.root)[0]
    depth = sample.load_depth_mm()
    assert depth.dtype == np.float32 and depth.shape == (54, 96)
    valid = valid_depth(depth)
    assert not valid[0, :4].any() and not valid[1, :4].any() and valid[5:, 5:].all()
    net = normalise_depth(depth)
    assert np.isfinite(net).all() and net.min() >= 0 and net.max() <= 1
    # invalid readings take the mean of the valid ones (paper), mm -> m, / 2 m
    assert net[0, 0] == pytest.approx(depth[valid].mean() / 2000.0, rel=1e-5)
    rgb = sample.load_rgb()
    assert rgb.shape == (54, 96, 3) and rgb.dtype == np.uint8


def test_bad_depth_and_image_name_the_file(vicos_tree):
    sample = open_dataset(vicos_tree.root)[0]
    sample.depth_path.write_bytes(b"junk")
    with pytest.raises(DatasetError, match=str(sample.depth_path)):
        sample.load_depth_mm()
    sample.depth_path.unlink()
    with pytest.raises(DatasetError, match="depth file not found"):
        load_depth_mm(sample.depth_path)
    sample.rgb_path.write_bytes(b"junk")
    with pytest.raises(DatasetError, match=str(sample.rgb_path)):
        sample.load_rgb()


def test_malformed_annotation_names_the_json(vicos_tree):
    path = vicos_tree.root / "bg=white_desk" / "annotations.json"
    data = json.loads(path.read_text())
    data[next(iter(data))] = {"points": [[1, 2]]}
    path.write_text(json.dumps(data))
    with pytest.raises(DatasetError, match="bg=white_desk/annotations.json: entry"):
        open_dataset(vicos_tree.root)


@pytest.mark.parametrize(("name", "count", "cloths", "backgrounds"), [
    ("train", 4, {"big_towel"}, {"white_desk"}),
    ("test", 12, {"big_towel", "cotton_napkin"}, {"white_desk", "festive_tablecloth"}),
    ("novel_cloth", 4, {"cotton_napkin"}, {"white_desk"}),
    ("novel_background", 4, {"big_towel"}, {"festive_tablecloth"}),
    ("novel_both", 4, {"cotton_napkin"}, {"festive_tablecloth"}),
    ("all", 16, {"big_towel", "cotton_napkin"}, {"white_desk", "festive_tablecloth"})])
def test_splits_from_conf(vicos_tree, name, count, cloths, backgrounds):
    selected = filter_samples(open_dataset(vicos_tree.root), load_split(name))
    assert len(selected) == count
    assert {s.tags["cloth"] for s in selected} == cloths
    assert {s.tags["background"] for s in selected} == backgrounds


def test_train_and_test_partition_the_dataset(vicos_tree):
    ds = open_dataset(vicos_tree.root)
    train = {s.key for s in filter_samples(ds, load_split("train"))}
    test = {s.key for s in filter_samples(ds, load_split("test"))}
    assert not train & test and train | test == {s.key for s in ds}


def test_split_config_errors():
    with pytest.raises(KeyError, match="unknown split 'tset'"):
        load_split("tset")
    with pytest.raises(KeyError, match="inclde"):
        split_from_config({"name": "x", "inclde": []})


def test_predictions_round_trip(tmp_path):
    preds = {"bg=a/cloth=b/rgb/image_0000_view0_ls0_camera0.jpg":
             ImagePrediction(points=[[1.5, 2.25], [3, 4]], scores=[0.9, 0.1], angles=[0.5, -3.0],
                             image_size=(1920, 1080)),
             "empty.jpg": ImagePrediction(points=np.zeros((0, 2)), scores=[])}
    write_predictions(tmp_path / "p.json", preds, meta={"model": "x"})
    back = read_predictions(tmp_path / "p.json")
    assert set(back) == set(preds)
    for key, p in preds.items():
        np.testing.assert_array_equal(back[key].points, p.points)
        np.testing.assert_array_equal(back[key].scores, p.scores)
        assert (back[key].angles is None) == (p.angles is None)
        assert back[key].image_size == p.image_size
    (tmp_path / "bad.json").write_text(json.dumps({"images": {"k": {"points": [[1, 2]], "scores": [1, 2]}}}))
    with pytest.raises(DatasetError, match="bad.json: image 'k'"):
        read_predictions(tmp_path / "bad.json")


def test_synthetic_tags_from_the_manifest_reach_the_breakdown(vicos_tree):
    from evaluation import evaluate_predictions

    keys = vicos_tree.keys
    manifest = {"generator_version": "test", "sample_tags": {k: {"texture_family": "waffle" if i % 2 else "plain"}
                                                             for i, k in enumerate(keys)}}
    (vicos_tree.root / "manifest.json").write_text(json.dumps(manifest))
    ds = open_dataset(vicos_tree.root)
    assert ds.manifest["generator_version"] == "test"
    assert ds[1].tags["texture_family"] == "waffle" and ds[1].tags["cloth"] == "big_towel"
    results = evaluate_predictions(ds, {}, breakdown_tags=None)
    assert set(results["by_tag"]["texture_family"]) == {"plain", "waffle"}
    assert results["by_tag"]["texture_family"]["plain"]["num_images"] == 8
