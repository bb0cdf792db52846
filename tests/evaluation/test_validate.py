"""The validator: every bad input is reported, naming the file; the CLI exits 1."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fixtures.vicos_tree import build_vicos_tree

from dataset_contract.validation import errors, validate_dataset
from evaluation.validate import main

KEY = "cloth=big_towel/rgb/image_0001_view0_ls5_camera0.jpg"
BG = "bg=white_desk"


def rgb(tree, key=KEY) -> Path:
    return tree.root / BG / key


def depth(tree, key=KEY) -> Path:
    return rgb(tree, key).parent.parent / "depth" / (rgb(tree, key).stem + ".npy")


def annotations(tree) -> Path:
    return tree.root / BG / "annotations.json"


def edit_annotations(tree, edit) -> None:
    data = json.loads(annotations(tree).read_text())
    edit(data)
    annotations(tree).write_text(json.dumps(data))


def the_error(tree) -> str:
    problems = errors(validate_dataset(tree.root))
    assert len(problems) == 1, problems
    return str(problems[0])


def test_valid_trees_have_no_problem(vicos_tree, vicos_tree_root_annotations):
    assert validate_dataset(vicos_tree.root) == []
    assert validate_dataset(vicos_tree_root_annotations.root) == []
    assert main([str(vicos_tree.root)]) == 0


def test_rgb_only_dataset_needs_no_depth(tmp_path):
    tree = build_vicos_tree(tmp_path / "d", with_depth=False)
    assert validate_dataset(tree.root) == []


def test_missing_image(vicos_tree):
    rgb(vicos_tree).unlink()
    assert the_error(vicos_tree).startswith(f"error: {rgb(vicos_tree)}: image file not found")


def test_missing_depth(vicos_tree):
    depth(vicos_tree).unlink()
    assert the_error(vicos_tree).startswith(f"error: {depth(vicos_tree)}: depth file not found")


def test_unreadable_image(vicos_tree):
    rgb(vicos_tree).write_bytes(b"this is not a jpeg")
    assert f"{rgb(vicos_tree)}: unreadable image" in the_error(vicos_tree)


def test_truncated_image(vicos_tree):
    data = rgb(vicos_tree).read_bytes()
    rgb(vicos_tree).write_bytes(data[: len(data) // 2])
    assert f"{rgb(vicos_tree)}: truncated image" in the_error(vicos_tree)


def test_unreadable_depth(vicos_tree):
    depth(vicos_tree).write_bytes(b"\x93NUMPY garbage")
    assert f"{depth(vicos_tree)}: unreadable depth file" in the_error(vicos_tree)


def test_depth_of_the_wrong_size(vicos_tree):
    np.save(depth(vicos_tree), np.zeros((10, 10), np.float32))
    assert f"{depth(vicos_tree)}: depth is 10x10 but the image is 96x54" in the_error(vicos_tree)


def test_depth_not_2d(vicos_tree):
    np.save(depth(vicos_tree), np.zeros((54, 96, 3), np.float32))
    assert f"{depth(vicos_tree)}: depth must be 2-D" in the_error(vicos_tree)


def test_point_outside_the_image(vicos_tree):
    edit_annotations(vicos_tree, lambda d: d[KEY]["points"].append([500.0, 10.0, 490.0, 5.0]))
    assert the_error(vicos_tree).startswith(f"error: {annotations(vicos_tree)}: entry '{BG}/{KEY}': point")
    assert "outside the 96x54 image" in the_error(vicos_tree)


def test_approach_point_outside_is_fine(vicos_tree):
    edit_annotations(vicos_tree, lambda d: d[KEY]["points"].append([2.0, 2.0, -10.0, -10.0]))
    assert validate_dataset(vicos_tree.root) == []


@pytest.mark.parametrize("entry", [
    {"points": [[1, 2, 3]]}, {"points": "none"}, {"pts": []}, [1, 2, 3, 4], {"points": [[1, 2, 3, "x"]]},
    {"points": [[1, 2, 3, True]]}, {"points": [], "surface_pitch": "flat"}])
def test_malformed_entry(vicos_tree, entry):
    edit_annotations(vicos_tree, lambda d: d.__setitem__(KEY, entry))
    message = the_error(vicos_tree)
    assert message.startswith(f"error: {annotations(vicos_tree)}: entry '{KEY}'")


def test_nan_in_json_is_malformed(vicos_tree):
    text = annotations(vicos_tree).read_text()
    data = json.loads(text)
    data[KEY]["points"] = [[float("nan"), 1.0, 2.0, 3.0]]
    annotations(vicos_tree).write_text(json.dumps(data))  # json writes NaN
    assert "must be 4 finite numbers" in the_error(vicos_tree)


def test_image_without_entry(vicos_tree):
    extra = rgb(vicos_tree, "cloth=big_towel/rgb/image_0099_view1_ls2_camera0.jpg")
    extra.write_bytes(rgb(vicos_tree).read_bytes())
    np.save(extra.parent.parent / "depth" / (extra.stem + ".npy"), np.zeros((54, 96), np.float32))
    assert the_error(vicos_tree) == f"error: {extra}: image has no annotation entry"


def test_annotation_json_not_parseable(vicos_tree):
    annotations(vicos_tree).write_text('{"cloth=big_towel/rgb/x.jpg": {"points": [')
    # one cause, one problem: its images are not also listed as unannotated
    assert the_error(vicos_tree).startswith(f"error: {annotations(vicos_tree)}: not valid JSON")


def test_annotation_top_level_not_an_object(vicos_tree):
    annotations(vicos_tree).write_text("[]")
    assert any("top level must be an object" in str(p) and str(annotations(vicos_tree)) in str(p)
               for p in validate_dataset(vicos_tree.root))


def test_no_annotations_at_all(tmp_path):
    (tmp_path / "empty").mkdir()
    assert "no annotations.json" in str(validate_dataset(tmp_path / "empty")[0])
    assert "dataset folder not found" in str(validate_dataset(tmp_path / "missing")[0])


def test_root_and_background_files_disagree(vicos_tree):
    (vicos_tree.root / "annotations.json").write_text(json.dumps({f"{BG}/{KEY}": {"points": []}}))
    message = the_error(vicos_tree)
    assert str(annotations(vicos_tree)) in message and "disagrees" in message


def test_mask_of_the_wrong_size(tmp_path):
    tree = build_vicos_tree(tmp_path / "m", with_mask=True)
    assert validate_dataset(tree.root) == []
    from PIL import Image

    mask = rgb(tree).parent.parent / "mask" / (rgb(tree).stem + ".png")
    Image.fromarray(np.zeros((5, 5), np.uint8)).save(mask)
    assert f"{mask}: mask is 5x5 but the image is 96x54" in the_error(tree)


def test_degenerate_approach_point_is_a_warning(vicos_tree):
    edit_annotations(vicos_tree, lambda d: d[KEY]["points"].append([5.0, 5.0, 5.0, 5.0]))
    problems = validate_dataset(vicos_tree.root)
    assert [p.severity for p in problems] == ["warning"] and "angle is undefined" in problems[0].message
    assert main([str(vicos_tree.root)]) == 0


def test_every_problem_is_listed_and_cli_exits_1(vicos_tree):
    rgb(vicos_tree).unlink()
    other = "cloth=cotton_napkin/rgb/image_0002_view3_ls1_camera0.jpg"
    depth(vicos_tree, other).unlink()
    edit_annotations(vicos_tree, lambda d: d.__setitem__("cloth=cotton_napkin/rgb/image_0001_view0_ls5_camera0.jpg",
                                                         {"points": [[1, 2]]}))
    assert len(errors(validate_dataset(vicos_tree.root))) == 3
    proc = subprocess.run([sys.executable, "-m", "evaluation.validate", str(vicos_tree.root)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 1
    assert str(rgb(vicos_tree)) in proc.stdout and str(depth(vicos_tree, other)) in proc.stdout
    assert "3 error(s)" in proc.stdout
