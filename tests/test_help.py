"""Every command's ``--help`` is its own page (conf/hydra/help/<app>.yaml): what it does,
usage and examples, status 0; not Hydra's generic page listing every config group."""

from __future__ import annotations

import pytest
from cli_helpers import REPO, files_under, run_cli

APPS = {  # module -> the start of its description
    "simgen": "python -m simgen: generate a synthetic towel dataset",
    "simgen.card": "python -m simgen.card: write a dataset card",
    "simgen.contact_sheet": "python -m simgen.contact_sheet: draw a contact sheet",
    "simgen.finalize": "python -m simgen.finalize: rebuild a generated dataset's annotations.json",
    "simgen.vicos_standin": "python -m simgen.vicos_standin: write a small simgen set in the ViCoS",
    "evaluation": "python -m evaluation: score a predictions file",
    "training": "python -m training: train a corner detector",
    "training.predict": "python -m training.predict: run a detector over a single image",
    "training.export_onnx": "python -m training.export_onnx: export a checkpoint's network",
    "training.web": "python -m training.web: serve a web page around a detector",
    "training.localization.locnet_train": "python -m training.localization.locnet_train (make train-locnet)",
    "pipeline.compare": "python -m pipeline.compare (make compare): the methods side by side on the CPU",
    "pipeline.demo": "python -m pipeline.demo (make demo): the whole loop on a CPU",
    "pipeline.shift_suite": "python -m pipeline.shift_suite: score the demo's trained model",
    "pipeline.reproduce": "python -m pipeline.reproduce (make reproduce-table2|3|4)",
    "pipeline.release_detector": "python -m pipeline.release_detector (make detectors): build a detector",
}


def test_every_hydra_app_has_a_page():
    pages = {p.stem for p in (REPO / "conf" / "hydra" / "help").glob("*.yaml")} - {"common"}
    assert len(pages) == len(APPS)


@pytest.mark.parametrize("module", sorted(APPS))
def test_help_describes_the_command(tmp_path, module):
    done = run_cli(module, "--help", cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    text = done.stdout
    assert text.startswith(APPS[module]), text[:300]
    assert "Usage: python -m " in text and "Example" in text and "--cfg job" in text
    assert "Powered by Hydra" not in text and "== Configuration groups ==" not in text
    assert files_under(tmp_path) == []
