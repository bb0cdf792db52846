"""``make compare`` end to end at toy scale: the demo's generation (tiny frames), every method
trained through the shared trainer with tiny models (two seeds for two of them, the epoch
plan from a probe), scored on the held-out set with the threshold picked on training
images; the Markdown, CSV and JSON tables hold one row per run and per method; a rerun
resumes (nothing trained or scored again) and reuses the generated data."""

from __future__ import annotations

import csv
import json

import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf
from pipeline_helpers import CONF, run_or_skip_without_gl, single_thread  # noqa: F401

from dataset_contract.cli import InputError
from pipeline.compare import plan_runs, run, summarise, verdict

pytestmark = [pytest.mark.usefixtures("single_thread")]

TINY_DEMO = ['generation.train.n=3', 'generation.test.n=2', 'generation.workers=1',
             'generation.common_overrides=["camera.width=64","camera.height=64","camera.fx=77.25",'
             '"camera.fy=77.25","preset=fast","crumple=flat","scene=table_only"]']
TINY_TRAIN = ('train_overrides=["experiment=cpu_demo","data.size=64","trainer.max_steps=3",'
              '"trainer.num_workers=0","trainer.progress=false","trainer.tensorboard=false"]')
TINY_MODELS = "models={cedirnet:tiny,heatmap:heatmap_tiny,centernet:centernet_tiny,faster_rcnn:faster_rcnn_tiny}"


def compose_compare(overrides):
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        return compose(config_name="compare", overrides=overrides)


def test_plan_runs_two_seeds_for_the_seeded_methods(tmp_path):
    cfg = compose_compare([f"out={tmp_path}"])
    names = [spec.name for spec in plan_runs(cfg)]
    assert names == ["cedirnet_seed0", "cedirnet_seed1", "heatmap_seed0", "heatmap_seed1", "centernet_seed0",
                     "centernet_seed1", "faster_rcnn_seed0"]
    cfg = compose_compare([f"out={tmp_path}", "methods=[heatmap,cedirnet]", "seeds=[3,4,5]",
                           "seeded_methods=[cedirnet]"])
    assert [spec.name for spec in plan_runs(cfg)] == ["heatmap_seed3", "cedirnet_seed3", "cedirnet_seed4",
                                                        "cedirnet_seed5"]
    # a seeded method left out of methods is not run; a name that is no method is refused
    assert [spec.name for spec in plan_runs(compose_compare([f"out={tmp_path}", "methods=[heatmap]"]))] == \
        ["heatmap_seed0", "heatmap_seed1"]
    with pytest.raises(ValueError, match="seeded_methods.*cedirnett"):
        plan_runs(compose_compare([f"out={tmp_path}", "seeded_methods=[cedirnett]"]))


def test_a_run_folder_is_reused_only_for_the_overrides_it_was_trained_with(tmp_path):
    from pipeline.compare import RUN_OVERRIDES, check_run_is_this_one, train_overrides

    cfg = compose_compare([f"out={tmp_path}"])
    spec = next(s for s in plan_runs(cfg) if s.name == "heatmap_seed0")
    train_root = tmp_path / "train"
    spec.run_dir.mkdir(parents=True)
    check_run_is_this_one(cfg, spec, train_root)  # a run from before the record: taken as it is
    record = spec.run_dir / RUN_OVERRIDES
    record.write_text(json.dumps({"overrides": train_overrides(cfg, spec, train_root)}))
    check_run_is_this_one(cfg, spec, train_root)
    budget = compose_compare([f"out={tmp_path}", "budget_minutes=15"])
    with pytest.raises(InputError, match=r"heatmap_seed0 was trained with other overrides: "
                                         r"trainer.max_minutes=15.0, \(was\) trainer.max_minutes=5.0"):
        check_run_is_this_one(budget, spec, train_root)
    record.write_text("{not json")
    with pytest.raises(InputError, match=f"{RUN_OVERRIDES}: unreadable run record"):
        check_run_is_this_one(cfg, spec, train_root)


def test_verdict_names_the_margin_and_the_seed_spread():
    def row(method, seed, f1):
        return {"method": method, "label": method, "seed": seed, "backbone": "b", "channels": "rgb", "steps": 10,
                "minutes": 1.0, "test_images": 5, **{f"{n}@{t}": f1 for t in ("20px", "10px", "5px")
                                                     for n in ("precision", "recall", "f1")}}

    rows = [row("cedirnet", 0, 0.60), row("cedirnet", 1, 0.56), row("heatmap", 0, 0.50), row("heatmap", 1, 0.52),
            row("faster_rcnn", 0, 0.55)]
    summary = summarise(rows, ["cedirnet", "heatmap", "faster_rcnn"])
    assert summary[0]["f1@20px"] == pytest.approx(0.58) and summary[0]["f1_spread"] == pytest.approx(0.04)
    assert summary[2]["f1_spread"] is None
    decision = verdict(summary)
    assert decision["leads"] is True and decision["best_other"] == "faster_rcnn"
    assert decision["margin_points"] == pytest.approx(3.0) and "within" in decision["text"]  # spread 4 points
    assert verdict(summarise(rows[2:], ["heatmap", "faster_rcnn"]))["leads"] is None


@pytest.mark.slow
@pytest.mark.gl
def test_compare_runs_end_to_end_and_resumes(tmp_path):
    pytest.importorskip("mujoco")
    demo_out = tmp_path / "demo"
    overrides = [f"out={tmp_path / 'compare'}", "threads=1", "calibration_images=3", "probe_steps=2",
                 "budget_minutes=1", TINY_TRAIN, TINY_MODELS]
    cfg = compose_compare(overrides)
    cfg.demo_overrides = OmegaConf.create([f"out={demo_out}", *TINY_DEMO])  # overrides for conf/demo.yaml
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        result = run_or_skip_without_gl(run, cfg)
        out = tmp_path / "compare"
        assert (demo_out / "data" / "train" / ".demo_generation.json").is_file()  # the demo's sets, by its code
        runs = ["cedirnet_seed0", "cedirnet_seed1", "heatmap_seed0", "heatmap_seed1", "centernet_seed0",
                "centernet_seed1", "faster_rcnn_seed0"]
        assert [r["run"] for r in result["rows"]] == runs
        for row in result["rows"]:
            assert row["steps"] == 3 and row["test_images"] == 2 and row["calibration_images"] == 3
            assert 0.0 <= row["f1@20px"] <= 1.0 and row["f1@5px"] <= row["f1@10px"] + 1e-9 <= row["f1@20px"] + 2e-9
            assert row["channels"] == "rgb" and row["planned_epochs"] >= 1
        assert [m["method"] for m in result["methods"]] == ["cedirnet", "heatmap", "centernet", "faster_rcnn"]
        assert result["methods"][0]["seeds"] == [0, 1] and result["methods"][0]["f1_spread"] is not None
        assert result["verdict"]["leads"] in (True, False)

        with open(out / "compare_runs.csv") as f:
            table = list(csv.DictReader(f))
        assert len(table) == 7 and {r["Seed"] for r in table} == {"0", "1"}
        assert {"Backbone", "Steps", "Minutes", "P [%]", "R [%]", "F1@20 [%]", "F1@10 [%]", "F1@5 [%]",
                "Test images"} <= set(table[0])
        assert all(r["Test images"] == "2" and r["Steps"] == "3/" + r["Steps"].split("/")[1] for r in table)
        # the heatmap methods' peak windows were picked on the calibration images from conf/compare.yaml's
        # candidates; Faster R-CNN decodes boxes and keeps its own decoding
        windows = {r["run"]: r["peak_window"] for r in result["rows"]}
        assert windows["centernet_seed0"] in cfg.peak_windows.centernet
        assert windows["heatmap_seed1"] in cfg.peak_windows.heatmap and windows["faster_rcnn_seed0"] is None
        assert [r["Peak window"] for r in table][-1] == "own"
        for row in result["rows"][:6]:  # the chosen window is the first of the best on the training images
            tried = {int(w): f1 for w, f1 in row["train_f1_by_peak_window"].items()}
            assert list(tried) == list(cfg.peak_windows[row["method"]])
            assert row["peak_window"] == next(w for w, f1 in tried.items() if f1 == max(tried.values()))
        with open(out / "compare_methods.csv") as f:
            methods = list(csv.DictReader(f))
        assert [r["Method"] for r in methods] == ["CeDiRNet-3DoF", "Cloth keypoints (heatmaps)",
                                                  "CenterNet (heatmap + offset)", "Faster R-CNN (corner boxes)"]
        assert methods[2]["F1@20 spread"] != "-" and methods[3]["F1@20 spread"] == "-"
        markdown = (out / "compare.md").read_text()
        assert "**CeDiRNet-3DoF leads**" in markdown or "**CeDiRNet-3DoF does not lead**" in markdown
        assert markdown.count("| Faster R-CNN") == 2  # the method table and the run table
        assert ("heatmap: `method.centre_on_pixel=true loss.heatmap_loss=focal +model.upsample_logits=true`" in markdown
                and "cedirnet: `loss.hard_background_gamma=2.0`" in markdown)  # rows trained off their defaults
        assert "(`peak_windows`, in each method's output pixels): cedirnet 11, 21, 31;" in markdown
        stored = json.loads((out / "compare.json").read_text())
        assert len(stored["runs"]) == 7 and stored["verdict"]["text"] == result["verdict"]["text"]
        for name in runs:  # the epoch plan came from the probe and is stored with the run
            plan = json.loads((out / "runs" / name / "compare_plan.json").read_text())
            assert plan["probe"]["step_seconds"] > 0
        scored = {name: (out / "runs" / name / "compare_eval.json").stat().st_mtime_ns for name in runs}

        again = run(cfg)  # everything done: no training, no scoring, same table
        assert [r["f1@20px"] for r in again["rows"]] == [r["f1@20px"] for r in result["rows"]]
        assert scored == {name: (out / "runs" / name / "compare_eval.json").stat().st_mtime_ns for name in runs}

        # A changed method setting is not silently resumed or scored as the finished run it replaces.
        cfg.method_overrides.heatmap = ["loss.positive_weight=3.0"]
        with pytest.raises(InputError, match=r"heatmap_seed0 was trained with other overrides: "
                                             r"loss.positive_weight=3.0, \(was\) method.centre_on_pixel=true"):
            run(cfg)


def test_auto_epochs_round_up_when_the_trainer_fits_its_schedule_to_the_budget(tmp_path):
    """A probe that fits 1.5 epochs into the budget: with cpu_demo's fit_to_budget the plan is
    3 epochs (1.5 x plan_headroom 1.5, rounded up: the trainer ends the schedule where the
    budget ends, so the whole budget is used even when the run is faster than the probe),
    without it 1 (a plan that does not fit would be cut with its LR still high)."""
    from pipeline.compare import PROBE_LONG_SEGMENTS, RunSpec, planned_epochs, stored_probe, train_overrides

    train_root = tmp_path / "train"
    for fit_to_budget, expected in ((True, 3), (False, 1)):
        out = tmp_path / f"fit_{fit_to_budget}"
        (out / "probe").mkdir(parents=True)
        step = 0.9 * 60 * 5.0 / (1.5 * 250)
        with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
            cfg = compose(config_name="compare", overrides=[
                f"out={out}", "budget_minutes=5", "budget_fill=0.9", "plan_headroom=1.5", "probe_steps=10",
                f'train_overrides=["experiment=cpu_demo","trainer.fit_to_budget={str(fit_to_budget).lower()}"]'])
            probed = train_overrides(cfg, RunSpec("cedirnet", 0, out / "probe" / "cedirnet"), train_root, epochs=1000)
            (out / "probe" / "cedirnet.json").write_text(json.dumps(
                {"step_seconds": step, "steps_per_epoch": 250, "probe_steps": 10,
                 "long_segments": PROBE_LONG_SEGMENTS, "train_root": str(train_root), "train_set": None,
                 "overrides": probed}))
            assert stored_probe(cfg, "cedirnet", train_root)["step_seconds"] == step
            spec = RunSpec("cedirnet", 0, out / "cedirnet_seed0")
            spec.run_dir.mkdir()
            train_cfg = compose(config_name="train", overrides=train_overrides(cfg, spec, train_root))
            assert planned_epochs(cfg, spec, train_root, train_cfg) == expected
            assert planned_epochs(cfg, spec, train_root, train_cfg) == expected  # stored: a resumed run plans the same
            # the probe of other method settings (another head or loss: another step time) is measured again
            cfg.method_overrides.cedirnet = ["loss.hard_background_gamma=0.0"]
            assert stored_probe(cfg, "cedirnet", train_root) is None


def test_reports_name_the_command_line_overrides_they_were_made_with():
    from hydra.core.hydra_config import HydraConfig

    from pipeline.compare import COMPARE_COMMAND
    from pipeline.stages import with_command_line_overrides

    assert with_command_line_overrides(COMPARE_COMMAND) == COMPARE_COMMAND   # run(cfg) outside the CLI
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose(config_name="compare", overrides=["budget_minutes=15", "methods=[cedirnet,centernet]"],
                      return_hydra_config=True)
    HydraConfig.instance().set_config(cfg)
    try:
        assert with_command_line_overrides(COMPARE_COMMAND) == \
            f"{COMPARE_COMMAND}, with the overrides `budget_minutes=15 'methods=[cedirnet,centernet]'`"
        # an override the report's command already names (make detectors' channels=...) is not repeated
        assert with_command_line_overrides("`python -m x budget_minutes=15`") == \
            "`python -m x budget_minutes=15`, with the overrides `'methods=[cedirnet,centernet]'`"
        # ... only as a whole word: a command naming budget_minutes=150 does not name budget_minutes=15
        assert with_command_line_overrides("`python -m x budget_minutes=150`") == \
            "`python -m x budget_minutes=150`, with the overrides `budget_minutes=15 'methods=[cedirnet,centernet]'`"
    finally:
        HydraConfig.instance().cfg = None


def test_a_run_trained_on_another_generation_of_its_set_is_refused(tmp_path):
    """The demo's data regenerated in the same folder (another simgen version): a finished
    run would be skipped and scored as this set's. Its record names the set it was trained
    on, so it is refused, naming the run folder; so is a run recorded before sets were."""
    from pipeline.compare import RUN_OVERRIDES, RunSpec, check_trained_on_this_set
    from pipeline.stages import DONE_MARKER, generated_set_identity

    train_root = tmp_path / "train"
    train_root.mkdir()
    made = {"n": 8, "seed": 1, "overrides": [], "generator_version": "simgen-2.5.0", "configs_sha256": "a" * 16}
    (train_root / DONE_MARKER).write_text(json.dumps({**made, "wall_seconds": 3.0}))
    assert generated_set_identity(train_root) == made          # the request, not its timing
    spec = RunSpec("cedirnet", 0, tmp_path / "cedirnet_seed0")
    spec.run_dir.mkdir()
    record = spec.run_dir / RUN_OVERRIDES
    record.write_text(json.dumps({"overrides": [], "train_set": made}))
    check_trained_on_this_set(spec, record, train_root)        # the same set
    (train_root / DONE_MARKER).write_text(json.dumps({**made, "generator_version": "simgen-2.6.0"}))
    with pytest.raises(InputError, match=r"cedirnet_seed0.*another.*simgen-2\.5\.0.*simgen-2\.6\.0"):
        check_trained_on_this_set(spec, record, train_root)
    record.write_text(json.dumps({"overrides": []}))            # an older record: no set to trust
    with pytest.raises(InputError, match=r"cedirnet_seed0 does not record the set"):
        check_trained_on_this_set(spec, record, train_root)
