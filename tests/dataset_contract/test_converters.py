"""COCO keypoints and CeDiRNet-MuJoCo converters: round trips and consistency."""

from __future__ import annotations

import json

import numpy as np
import pytest

from dataset_contract import DatasetError, open_dataset
from dataset_contract.angles import approach_angle
from dataset_contract.cedirnet_mujoco import (
    export_cedirnet_mujoco,
    flat_stem,
    points_to_vectors,
    read_cedirnet_mujoco,
    vectors_to_points,
)
from dataset_contract.coco import from_coco, to_coco, write_annotations
from dataset_contract.convert import main


def test_coco_layout(vicos_tree):
    coco = to_coco(vicos_tree.root)
    assert coco["categories"][0]["keypoints"] == ["corner", "approach"]
    assert [im["file_name"] for im in coco["images"]] == vicos_tree.keys
    assert len(coco["annotations"]) == sum(len(p) for p in vicos_tree.points.values())
    by_id = {im["id"]: im for im in coco["images"]}
    for ann in coco["annotations"]:
        image = by_id[ann["image_id"]]
        x1, y1, v1, x2, y2, v2 = ann["keypoints"]
        assert (v1, v2) == (2, 1)
        assert ann["angle"] == pytest.approx(float(approach_angle(np.array([x1, y1, x2, y2]))))
        left, top, w, h = ann["bbox"]
        assert 0 <= left <= x1 <= left + w <= image["width"] and 0 <= top <= y1 <= top + h <= image["height"]
    json.dumps(coco)  # serialisable


def test_coco_round_trip_is_exact(vicos_tree, tmp_path):
    coco = json.loads(json.dumps(to_coco(vicos_tree.root)))
    entries = from_coco(coco)
    assert set(entries) == set(vicos_tree.keys)
    for key, entry in entries.items():
        np.testing.assert_array_equal(np.array(entry["points"]).reshape(-1, 4), vicos_tree.points[key])
    # written back as a canonical dataset next to the images, it reads the same
    for per_bg in vicos_tree.root.glob("*/annotations.json"):
        per_bg.unlink()
    write_annotations(vicos_tree.root, entries)
    ds = open_dataset(vicos_tree.root)
    assert all(np.array_equal(s.points, vicos_tree.points[s.key]) for s in ds)


def test_coco_approach_rebuilt_from_angle(vicos_tree):
    coco = to_coco(vicos_tree.root)
    for ann in coco["annotations"]:
        ann["keypoints"][3:] = [0, 0, 0]
    entries = from_coco(coco)
    for key, entry in entries.items():
        rows = np.array(entry["points"]).reshape(-1, 4)
        np.testing.assert_allclose(rows[:, :2], vicos_tree.points[key][:, :2])
        if len(rows):
            np.testing.assert_allclose(approach_angle(rows), approach_angle(vicos_tree.points[key]), atol=1e-12)


def test_bad_coco_is_reported(tmp_path):
    with pytest.raises(DatasetError, match="not a COCO"):
        from_coco({"annotations": []})
    with pytest.raises(DatasetError, match="6 keypoint values"):
        from_coco({"images": [{"id": 1, "file_name": "a.jpg"}],
                   "annotations": [{"id": 1, "image_id": 1, "keypoints": [1, 2, 2]}]})
    (tmp_path / "c.json").write_text("{")
    with pytest.raises(DatasetError, match="c.json"):
        from_coco(tmp_path / "c.json")


def test_coco_cli_round_trip(vicos_tree, tmp_path):
    assert main(["to-coco", str(vicos_tree.root), str(tmp_path / "c.json")]) == 0
    target = tmp_path / "copy"
    target.mkdir()
    assert main(["from-coco", str(tmp_path / "c.json"), str(target)]) == 0
    written = json.loads((target / "annotations.json").read_text())
    assert {k: np.array(v["points"]).reshape(-1, 4).tolist() for k, v in written.items()} == \
        {k: v.tolist() for k, v in vicos_tree.points.items()}
    assert main(["to-coco", str(tmp_path / "missing"), str(tmp_path / "x.json")]) == 1


@pytest.mark.parametrize("convention", ["outward", "vicos"])
def test_vectors_encode_the_angle(convention):
    rows = np.array([[10.0, 20.0, 0.0, 20.0], [5.0, 5.0, 5.0, 0.0], [3.0, 4.0, 8.0, 9.0]])
    vectors = points_to_vectors(rows, convention)
    theta = approach_angle(rows)
    sign = -1.0 if convention == "outward" else 1.0
    np.testing.assert_allclose(vectors[:, 2], sign * np.sin(theta), atol=1e-12)
    np.testing.assert_allclose(vectors[:, 3], sign * np.cos(theta), atol=1e-12)
    np.testing.assert_allclose(np.hypot(vectors[:, 2], vectors[:, 3]), 1.0)
    back = vectors_to_points(vectors, convention)
    np.testing.assert_allclose(back[:, :2], rows[:, :2])
    np.testing.assert_allclose(np.cos(approach_angle(back) - theta), 1.0)
    # outward: (sin, cos) is the unit vector from the corner to the approach point
    out = points_to_vectors(rows[:1], "outward")[0]
    assert (out[2], out[3]) == pytest.approx((-1.0, 0.0))


def test_cedirnet_mujoco_export(vicos_tree, tmp_path):
    out = tmp_path / "mujoco"
    assert main(["to-cedirnet-mujoco", str(vicos_tree.root), str(out)]) == 0
    vectors = read_cedirnet_mujoco(out)
    assert set(vectors) == set(vicos_tree.keys)
    for key, v in vectors.items():
        stem = flat_stem(key)
        assert (out / "rgb" / f"{stem}.jpg").is_file() and (out / "depth" / f"{stem}.npy").is_file()
        assert v.dtype == np.float32 and v.shape == (len(vicos_tree.points[key]), 4)
        np.testing.assert_allclose(v, points_to_vectors(vicos_tree.points[key]), atol=1e-5)
    assert flat_stem("bg=white_desk/cloth=big_towel/rgb/image_0000_view3_ls5_camera0.jpg") == \
        "bg=white_desk__cloth=big_towel__image_0000_view3_ls5_camera0"
    export_cedirnet_mujoco(vicos_tree.root, tmp_path / "copied", convention="vicos", link=False)
    assert json.loads((tmp_path / "copied" / "index.json").read_text())["convention"] == "vicos"
