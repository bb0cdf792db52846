"""The main job end to end at toy scale: simgen -> train -> threshold on training images ->
evaluate on unseen textures -> report.md, PR curve and gallery; a rerun resumes."""

from __future__ import annotations

import json

import pytest
from hydra import compose, initialize_config_dir
from pipeline_helpers import CONF, single_thread  # noqa: F401

from training.demo import run

pytestmark = [pytest.mark.usefixtures("single_thread"), pytest.mark.slow, pytest.mark.gl]

TINY = ('train_overrides=["experiment=cpu_demo","model=tiny","data.size=64","trainer.max_steps=3",'
        '"trainer.num_workers=0","trainer.progress=false"]')


def test_demo_runs_end_to_end_and_resumes(tmp_path):
    pytest.importorskip("mujoco")
    overrides = [f"out={tmp_path / 'demo'}", "generation.train.n=3", "generation.test.n=2", "generation.workers=1",
                 'generation.common_overrides=["camera.width=64","camera.height=64","camera.fx=77.25",'
                 '"camera.fy=77.25","preset=fast","crumple=flat","scene=table_only"]', TINY,
                 "calibration_images=3", "gallery_images=2", "threads=1"]
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        try:
            summary = run(compose(config_name="demo", overrides=overrides))
        except Exception as error:  # no EGL/OSMesa here: a readable skip, not a failure
            if "GL" in str(error) or "render" in str(error).lower():
                pytest.skip(f"off-screen rendering unavailable: {error}")
            raise
        out = tmp_path / "demo"
        report = (out / "report.md").read_text()
        assert "F1@20px" in report and "pr_curve.png" in report and "gallery/gallery.jpg" in report
        assert (out / "pr_curve.png").stat().st_size > 0 and (out / "gallery" / "gallery.jpg").is_file()
        results = json.loads((out / "results.json").read_text())
        assert set(results) == {"test (native)", "test (768x768)", "train (native)"}
        assert 0.0 <= summary["f1@20px"] <= 1.0
        first_steps = summary
        again = run(compose(config_name="demo", overrides=overrides))  # everything done: skips and re-reports
        assert again["f1@20px"] == first_steps["f1@20px"]
