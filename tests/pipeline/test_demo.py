"""The main job end to end at toy scale: simgen -> train -> threshold on training images ->
evaluate on unseen textures -> report.md (with the configuration-class breakdown and the
shift suite), PR curve and gallery; a rerun resumes; the suite reruns on its own."""

from __future__ import annotations

import json

import pytest
import torch
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf
from pipeline_helpers import CONF, run_or_skip_without_gl, single_thread  # noqa: F401

from pipeline.demo import run
from pipeline.stages import DONE_MARKER

pytestmark = [pytest.mark.usefixtures("single_thread"), pytest.mark.slow, pytest.mark.gl]

TINY = ('train_overrides=["experiment=cpu_demo","model=tiny","data.size=64","trainer.max_steps=3",'
        '"trainer.num_workers=0","trainer.progress=false"]')
#: Tiny shift sets with overrides simgen has today: a new seed, the reused test set, a wide
#: frame (whole-frame evaluation of another aspect) and one override simgen does not know,
#: which must be reported as failed without stopping the others.
TINY_SETS = {
    "in_distribution": {"seed": 11, "overrides": ["textures.split=train"]},
    "unseen_textures": {"reuse": "test"},
    "wide_frame": {"seed": 12, "overrides": ["textures.split=train", "camera.width=114", "camera.cx=null"]},
    "not_yet_in_simgen": {"seed": 13, "overrides": ["camera.no_such_key=1"]},
}


def test_demo_runs_end_to_end_and_resumes(tmp_path):
    pytest.importorskip("mujoco")
    overrides = [f"out={tmp_path / 'demo'}", "generation.train.n=3", "generation.test.n=2", "generation.workers=1",
                 'generation.common_overrides=["camera.width=64","camera.height=64","camera.fx=77.25",'
                 '"camera.fy=77.25","preset=fast","crumple=flat","scene=table_only"]', TINY,
                 "calibration_images=3", "gallery_images=2", "threads=1", "shift_suite.n=2"]
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose(config_name="demo", overrides=overrides)
        cfg.shift_suite.sets = OmegaConf.create(TINY_SETS)
        summary = run_or_skip_without_gl(run, cfg)
        out = tmp_path / "demo"
        report = (out / "report.md").read_text()
        assert "F1@20px" in report and "pr_curve.png" in report and "gallery/gallery.jpg" in report
        assert "ViCoS configuration class" in report and "## Shift suite" in report
        assert (out / "pr_curve.png").stat().st_size > 0 and (out / "gallery" / "gallery.jpg").is_file()
        results = json.loads((out / "results.json").read_text())
        assert set(results) == {"test (native)", "test (short side 768)", "train (native)"}
        assert results["test (short side 768)"]["meta"]["eval_resize"] == "short_side"
        assert 0.0 <= summary["f1@20px"] <= 1.0
        # the detector file carries the threshold the demo picked, so predict needs no flag
        from training.inference import GraspPointDetector

        detector = GraspPointDetector.from_checkpoint(out / "detector.pt")
        assert detector.threshold == pytest.approx(summary["threshold"])
        assert f"checkpoint={out / 'detector.pt'}" in report
        # the other shipped LocNet gets a threshold of its own, picked the same way
        stored = torch.load(out / "detector.pt", weights_only=True)["config"]["trainer"]["kind_thresholds"]
        assert set(stored) == {"locnet_lite"} and "`localizer_kind=locnet_lite`" in report
        lite = GraspPointDetector.from_checkpoint(out / "detector.pt", localizer="locnet_lite")
        assert lite.threshold == pytest.approx(stored["locnet_lite"])
        assert GraspPointDetector.from_checkpoint(out / "detector.pt", localizer="voting").threshold == \
            pytest.approx(summary["threshold"])  # no threshold of its own: the run's
        trained, shipped = (torch.load(path, weights_only=True)["model"] for path in
                            (out / "train" / "last.pt", out / "detector.pt"))
        assert all(torch.equal(trained[name], shipped[name]) for name in trained)

        suite = json.loads((out / "shift_suite.json").read_text())
        sets = suite["sets"]
        assert list(sets) == list(TINY_SETS) and suite["reference"] == "in_distribution"
        assert sets["not_yet_in_simgen"]["status"] == "failed" and "no_such_key" in sets["not_yet_in_simgen"]["error"]
        for name in ("in_distribution", "unseen_textures", "wide_frame"):
            assert sets[name]["status"] == "ok", sets[name]["error"]
        assert sets["unseen_textures"]["f1@20px"] == pytest.approx(results["test (native)"]["metrics"]["f1@20px"])
        assert sets["wide_frame"]["num_images"] == 2
        reference = sets["in_distribution"]["f1@20px"]
        if reference > 0:
            assert sets["wide_frame"]["ratio_to_reference"] == pytest.approx(sets["wide_frame"]["f1@20px"] / reference)
            assert sets["wide_frame"]["pass"] == (sets["wide_frame"]["ratio_to_reference"] >= 0.9)
        assert "| not_yet_in_simgen |" in report and "not run:" in report
        # the suite's sets are generated before training (its budget is what all generation left)
        marker = out / "data" / "shift" / "in_distribution" / DONE_MARKER
        assert marker.stat().st_mtime < (out / "train" / "last.pt").stat().st_mtime
        assert "| shift-suite generation |" in report

        again = run(cfg)  # everything done: skips generation and training, re-reports
        assert again["f1@20px"] == summary["f1@20px"]

        from pipeline.shift_suite import run as suite_run

        alone = suite_run(cfg)  # the separate command on the demo's model gives the same numbers
        assert alone["wide_frame"]["f1@20px"] == sets["wide_frame"]["f1@20px"]
