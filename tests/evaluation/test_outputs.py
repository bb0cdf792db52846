"""Tables, plots and overlays render from results dicts / arrays."""

from __future__ import annotations

import csv
import io

import numpy as np
import pytest
from PIL import Image

from dataset_contract.predictions import ImagePrediction
from evaluation import evaluate_predictions
from evaluation.overlays import GT_COLOUR, PRED_COLOUR, draw_overlay, write_gallery
from evaluation.plots import plot_pr_curve, plot_tag_bars
from evaluation.tables import ablation_table, methods_table, related_methods_table, tag_table, write_tables


@pytest.fixture
def runs():
    samples = [{"key": f"k{i}", "points": np.array([[10.0 * i, 20.0, 10.0 * i - 5, 15.0]]), "image_size": (100, 100),
                "tags": {"cloth": "big_towel" if i % 2 else "cotton_napkin", "lighting": str(i % 3)}}
               for i in range(1, 7)]
    good = {s["key"]: ImagePrediction(points=s["points"][:, :2] + 1, scores=[0.9], angles=[0.8]) for s in samples}
    half = {s["key"]: ImagePrediction(points=s["points"][:, :2] + (1 if i % 2 else 30), scores=[0.5], angles=[0.0])
            for i, s in enumerate(samples)}
    return {"full model": evaluate_predictions(samples, good, eval_size=None),
            "w/o angle_reg": evaluate_predictions(samples, half, eval_size=None)}


def test_ablation_table_layout(runs):
    table = ablation_table(runs)
    assert table.header == ["Method", "P [%]", "R [%]", "F1 [%]", "Loc. [px]", "Orient. [deg]", "No pred."]
    assert table.rows[0][:4] == ["full model", "100.0", "100.0", "100.0"] and table.rows[0][-1] == "0/6"
    assert table.rows[0][4] == f"{np.sqrt(2):.1f}"
    assert table.rows[1][3] == "50.0"
    md = table.render("markdown")
    assert "| full model | 100.0 | 100.0 | 100.0 | 1.4 |" in md
    tex = table.render("latex")
    assert r"\toprule" in tex and r"w/o angle\_reg" in tex and r"P [\%]" in tex
    rows = list(csv.reader(io.StringIO(table.render("csv"))))
    assert rows[0][0] == "Method" and rows[2][0] == "w/o angle_reg"
    with pytest.raises(ValueError, match="unknown table format"):
        table.render("html")


def test_tag_and_methods_tables(runs):
    single = tag_table({"full model": runs["full model"]})
    assert single.header[-4:] == ["P [%]", "R [%]", "F1 [%]", "No pred."]
    assert ["cloth", "big_towel", "3", "100.0", "100.0", "100.0", "0/3"] in single.rows
    multi = tag_table(runs, tags=["cloth"])
    assert multi.header == ["Tag", "Value", "Images", "F1 [%] full model", "F1 [%] w/o angle_reg"]
    assert multi.rows == [["cloth", "big_towel", "3", "100.0", "0.0"],
                          ["cloth", "cotton_napkin", "3", "100.0", "100.0"]]
    methods = methods_table(runs, taus=(20, 10, 5, 2))
    assert methods.header == ["Method", "F1@20px", "F1@10px", "F1@5px", "F1@2px"]
    assert methods.rows[0] == ["full model", "100.0", "100.0", "100.0", "-"]


def test_tables_show_undefined_precision_and_images_without_predictions():
    samples = [{"key": f"k{i}", "points": np.array([[10.0, 20.0, 5.0, 15.0]]), "image_size": (100, 100),
                "tags": {"cloth": "big_towel"}} for i in range(4)]
    nothing = evaluate_predictions(samples, {s["key"]: ImagePrediction(points=np.zeros((0, 2)), scores=[])
                                             for s in samples}, eval_size=None)
    some = evaluate_predictions(samples, {"k0": ImagePrediction(points=[[10.0, 20.0]], scores=[0.9])}, eval_size=None)
    table = ablation_table({"finds nothing": nothing, "finds one": some})
    assert table.rows[0][:4] == ["finds nothing", "n/a", "0.0", "0.0"] and table.rows[0][-1] == "4/4"
    assert table.rows[1][1] == "100.0" and table.rows[1][-1] == "3/4"
    assert "counts as P = 100 %" in table.caption and "n/a" in table.caption
    assert ["cloth", "big_towel", "4", "n/a", "0.0", "0.0", "4/4"] in tag_table({"x": nothing}).rows
    related = related_methods_table([{"model": "m", "backbone": "b", "epochs": "1", "paper_f1": 50.0,
                                      "results": nothing}])
    assert related.rows[0][4] == "n/a"


def test_write_tables_and_plots(runs, tmp_path):
    paths = write_tables(runs, tmp_path)
    assert sorted(p.name for p in paths) == sorted(f"{stem}.{ext}" for stem in
                                                   ("table2_ablation", "table3_tags", "table4_methods")
                                                   for ext in ("md", "csv", "tex"))
    for path in (plot_pr_curve(runs, tmp_path / "pr.png"), plot_pr_curve(runs, tmp_path / "pooled.png", pooled=True),
                 plot_tag_bars(runs, tmp_path / "bars.png")):
        with Image.open(path) as im:
            assert im.format == "PNG" and im.size[0] > 200


def test_draw_overlay_marks_ground_truth_and_predictions():
    rgb = np.zeros((120, 160, 3), np.uint8)
    points = np.array([[40.0, 60.0, 20.0, 60.0]])  # approach from the left
    prediction = ImagePrediction(points=[[120, 30]], scores=[0.7], angles=[np.pi / 2])
    out = draw_overlay(rgb, points, prediction)
    assert out.shape == rgb.shape and out.dtype == np.uint8 and not rgb.any()
    green = np.all(out == GT_COLOUR, axis=-1)
    red = np.all(out == PRED_COLOUR, axis=-1)
    assert green[60, 25:40].any() and not green[60, 45:60].any()  # arrow only on the approach side
    assert red[28:33, 118:123].any()
    assert np.array_equal(draw_overlay(rgb, np.zeros((0, 4))), rgb)


def test_gallery(vicos_tree, tmp_path):
    from dataset_contract import open_dataset

    samples = open_dataset(vicos_tree.root).samples
    preds = {s.key: ImagePrediction(points=s.corners, scores=np.ones(len(s.corners))) for s in samples}
    paths = write_gallery(samples, preds, tmp_path, count=5, columns=2, thumb_width=64)
    assert len(paths) == 6 and paths[-1].name == "gallery.jpg"
    with Image.open(paths[-1]) as im:
        assert im.size == (128, 3 * 36)


def test_a_prediction_above_a_threshold_keeps_its_detections_and_their_extras_in_order():
    prediction = ImagePrediction(points=[[1, 2], [3, 4], [5, 6]], scores=[0.9, 0.2, 0.5], angles=[0.1, 0.2, 0.3],
                                 image_size=(64, 48), extra={"point_source": ["depth", "plane", "depth"], "note": "x"})
    kept = prediction.above(0.5)
    assert kept.points.tolist() == [[1, 2], [5, 6]]
    assert kept.scores.tolist() == [0.9, 0.5] and kept.angles.tolist() == [0.1, 0.3]
    assert kept.extra == {"point_source": ["depth", "depth"], "note": "x"} and kept.image_size == (64, 48)
    assert prediction.above(1.0).points.shape == (0, 2)


def test_gallery_draws_only_the_detections_at_its_threshold(vicos_tree, tmp_path):
    from dataset_contract import open_dataset

    samples = [s for s in open_dataset(vicos_tree.root).samples if len(s.corners)][:2]
    preds = {s.key: ImagePrediction(points=s.corners, scores=np.full(len(s.corners), 0.3)) for s in samples}
    above = write_gallery(samples, preds, tmp_path / "above", count=2, score_threshold=0.2)
    below = write_gallery(samples, preds, tmp_path / "below", count=2, score_threshold=0.5)
    bare = write_gallery(samples, {}, tmp_path / "bare", count=2)
    assert below[0].read_bytes() == bare[0].read_bytes()  # every detection under the threshold: none drawn
    assert above[0].read_bytes() != bare[0].read_bytes()
