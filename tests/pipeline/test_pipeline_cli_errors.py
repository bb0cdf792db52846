"""``python -m pipeline.reproduce``, ``pipeline.demo``, ``pipeline.shift_suite`` and ``pipeline.compare`` refuse a
missing path or a bad setting in one line naming it, exit status 2, before they train,
simulate or write anything (no out folder, no Hydra run folder, no ./outputs folder)."""

from __future__ import annotations

import pytest
from cli_helpers import assert_refused, files_under, run_cli


@pytest.fixture
def workdir(tmp_path):
    (tmp_path / "cwd").mkdir()
    (tmp_path / "a_file").write_text("x")
    return tmp_path


def _refused(workdir, module, prog, args, named):
    before = files_under(workdir)
    assert_refused(run_cli(module, *args, cwd=workdir / "cwd"), prog, *named)
    assert files_under(workdir) == before, "a refused run wrote files"


def test_reproduce_refuses_missing_dataset_table_and_checkpoints(workdir, vicos_tree):
    out = f"out={workdir / 'out'}"
    _refused(workdir, "pipeline.reproduce", "reproduce", [f"dataset_root={workdir / 'nothing'}", out],
             ["nothing", "VICOS_ROOT"])
    _refused(workdir, "pipeline.reproduce", "reproduce", ["table=table9", out], ["table='table9'", "table2"])
    _refused(workdir, "pipeline.reproduce", "reproduce",
             [f"dataset_root={vicos_tree.root}", f"+checkpoints={{finetune_vicos:{workdir / 'none.pt'}}}", out],
             ["checkpoints.finetune_vicos=", "none.pt", "not found"])
    _refused(workdir, "pipeline.reproduce", "reproduce",
             [f"dataset_root={vicos_tree.root}", f"+checkpoints={{finetune_vicoss:{workdir / 'a_file'}}}", out],
             ["unknown row", "finetune_vicoss"])
    _refused(workdir, "pipeline.reproduce", "reproduce", [f"dataset_root={vicos_tree.root}", "dry_runn=true", out],
             ["dry_runn"])


def test_demo_refuses_bad_out_sizes_and_train_overrides_before_simulating(workdir):
    out = f"out={workdir / 'demo'}"
    _refused(workdir, "pipeline.demo", "demo", [f"out={workdir / 'a_file'}"], ["out=", "a_file", "is a file"])
    _refused(workdir, "pipeline.demo", "demo", [out, "generation.train.n=0"], ["generation.train.n"])
    _refused(workdir, "pipeline.demo", "demo",
             [out, f'train_overrides=["experiment=cpu_demo","trainer.init_from={workdir / "none.pt"}"]'],
             ["train_overrides", "trainer.init_from=", "none.pt", "not found"])
    _refused(workdir, "pipeline.demo", "demo", [out, 'train_overrides=["trainer.batch_size=0"]'],
             ["train_overrides", "trainer.batch_size"])
    _refused(workdir, "pipeline.demo", "demo", [out, 'train_overrides=["trainer.epochss=1"]'],
             ["train_overrides", "trainer.epochss"])


def test_shift_suite_without_a_demo_model(workdir):
    _refused(workdir, "pipeline.shift_suite", "shift_suite", [f"out={workdir / 'no_demo'}"],
             ["out=", "no_demo", "last.pt", "pipeline.demo"])


@pytest.mark.parametrize("args, named", [
    (["methods=[cedirnet,cedirnett]"], ["methods", "cedirnett", "conf/method", "heatmap"]),
    (["methods=[]"], ["methods is empty"]),
    (["seeds=[]"], ["seeds"]),
    (["seeds=[0,1.5]"], ["seeds[1]", "1.5"]),
    (["seeds=3"], ["seeds", "list"]),
    (["seeded_methods=[cedirnett]"], ["seeded_methods", "cedirnett", "unknown"]),
    (["models.heatmap=heatmap_mobilenet"], ["models.heatmap=heatmap_mobilenet", "conf/model"]),
    (["budget_minutes=0"], ["budget_minutes"]),
    (["budget_minutes=-2"], ["budget_minutes", "-2"]),
    (["epochs=0"], ["epochs", "auto"]),
    (["epochs=sometimes"], ["epochs", "sometimes"]),
    (["plan_headroom=0.8"], ["plan_headroom", "0.8", ">= 1"]),
    (['demo_overrides=["generation.train.n=0"]'], ["demo_overrides", "generation.train.n"]),
    (['train_overrides=["trainer.batch_size=0"]'], ["train_overrides", "trainer.batch_size"]),
    (["budget_minutess=3"], ["budget_minutess"]),               # a typo'd key: Hydra's error, on one line
    (['method_overrides={cedirnett: ["loss.hard_background_gamma=1.0"]}'], ["method_overrides", "cedirnett"]),
    (['+method_overrides.cedirnett=["loss.hard_background_gamma=1.0"]'], ["method_overrides.cedirnett", "conf/method"]),
    (['method_overrides.cedirnet=["loss.hard_background_gama=1.0"]'],
     ["method_overrides.cedirnet", "hard_background_gama"]),
    (["method_overrides={cedirnet: 3}"], ["method_overrides.cedirnet", "list"]),
    (["peak_windows.centernet=[3,4]"], ["peak_windows.centernet", "odd"]),
    (["peak_windows.heatmap=11"], ["peak_windows.heatmap", "list"]),
    (["+peak_windows.faster_rcnn=[3]"], ["peak_windows.faster_rcnn", "FasterRCNNMethod", "peak"]),
    (["+peak_windows.cedirnett=[3]"], ["peak_windows.cedirnett", "conf/method"]),
])
def test_compare_refuses_bad_settings_before_generating_or_training(workdir, args, named):
    _refused(workdir, "pipeline.compare", "compare", [f"out={workdir / 'compare'}", *args], named)


def test_compare_refuses_an_out_that_is_a_file(workdir):
    _refused(workdir, "pipeline.compare", "compare", [f"out={workdir / 'a_file'}"], ["out=", "a_file", "is a file"])
