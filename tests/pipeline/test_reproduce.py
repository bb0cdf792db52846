"""pipeline.reproduce on the ViCoS-like fixture: the plan (dry run), table assembly from
given checkpoints, and a clear error when the dataset is missing."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf
from pipeline_helpers import CONF, make_trainer, single_thread  # noqa: F401

from dataset_contract import DatasetError
from pipeline.reproduce import TABLE2, run

pytestmark = pytest.mark.usefixtures("single_thread")


def reproduce(overrides):
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        return run(compose(config_name="reproduce", overrides=overrides))


def test_missing_dataset_is_a_clear_error(tmp_path):
    with pytest.raises(DatasetError, match="VICOS_ROOT"):
        reproduce([f"dataset_root={tmp_path / 'nothing'}", f"out={tmp_path / 'out'}"])


def test_dry_run_plans_pretraining_then_fine_tuning(tmp_path, vicos_tree):
    result = reproduce([f"dataset_root={vicos_tree.root}", f"runs_root={tmp_path / 'runs'}", "dry_run=true",
                        f"out={tmp_path / 'out'}", "table=table2"])
    commands = [step["command"] for step in result["plan"]]
    assert len(commands) == 12  # 5 rows with pretraining (2 stages) + 2 rows without
    assert "experiment=pretrain_synthetic" in commands[0] and "experiment=finetune_vicos" in commands[1]
    shared = [c for c in commands if "shared_head" in c]
    assert "model.separate_heads=false" in shared[0] and "experiment=shared_head" in shared[1]
    assert not any(step["finished"] for step in result["plan"])
    assert result["tables"] == [] and not (tmp_path / "runs").exists()


@pytest.mark.parametrize("table", ["table2", "table3", "table4"])
def test_tables_are_assembled_from_checkpoints(tmp_path, vicos_tree, table):
    make_trainer(tmp_path / "tiny", vicos_tree.root, size=64, max_steps=1, augment=False).fit()
    checkpoint = str(tmp_path / "tiny" / "last.pt")
    runs = {"table2": [r.run_name for r in TABLE2], "table3": ["finetune_vicos"],
            "table4": ["rgb_only", "finetune_vicos"]}[table]
    rows = [r.name for r in TABLE2 if r.run_name in runs]
    mapping = "{" + ",".join(f"{run_name}:'{checkpoint}'" for run_name in runs) + "}"
    result = reproduce([f"dataset_root={vicos_tree.root}", f"runs_root={tmp_path / 'runs'}", f"table={table}",
                        f"out={tmp_path / 'out'}", f"+checkpoints={mapping}", "threshold=0.3",
                        "dry_run=true"])  # Table IV's baseline rows have no checkpoint here: do not train them
    assert result["rows"] == sorted(rows)
    markdown = [p for p in result["tables"] if p.endswith(".md")]
    assert markdown
    text = "".join(Path(path).read_text() for path in markdown)
    assert all(row in text for row in rows)
    results = json.loads((tmp_path / "out" / "results.json").read_text())
    assert set(results[rows[0]]) <= {"test", "novel_cloth", "novel_background", "novel_both"}
    assert "test" in results[rows[0]]


def test_table4_dry_run_lists_every_paper_row(tmp_path, vicos_tree):
    from pipeline_helpers import compose_config

    from pipeline.reproduce import TABLE4_PAPER

    result = reproduce([f"dataset_root={vicos_tree.root}", f"runs_root={tmp_path / 'runs'}", "dry_run=true",
                        f"out={tmp_path / 'out'}", "table=table4"])
    planned_rows = {step["row"] for step in result["plan"]}
    assert planned_rows == {p.row.name if p.row else p.model for p in TABLE4_PAPER}
    skipped = {step["row"] for step in result["plan"] if step.get("not_implemented")}
    assert skipped == {"DINO", "CenterNet++", "YOLOv7", "P2PNet", "PET"}
    for step in result["plan"]:  # every planned stage composes, RGB, with its method's paper-scale model
        if step["command"] is None:
            continue
        cfg = compose_config("train", step["command"].split()[3:])
        rgbd = step["row"] == "CeDiRNet-3DoF (RGB-D)"  # ours with depth, beside the paper's RGB rows
        assert (cfg.data.channels, cfg.model.in_channels) == (("rgbd", 4) if rgbd else ("rgb", 3))
        assert cfg.data.size == (512 if "experiment=pretrain_synthetic" in step["command"] else 768)
        if "method=heatmap" in step["command"]:
            assert cfg.model.encoder == "convnext_base" and cfg.method._target_.endswith("HeatmapMethod")
        if "method=faster_rcnn" in step["command"]:
            assert cfg.model.backbone == "resnext101_32x8d"
        if "method=detr" in step["command"] or "method=deformable_detr" in step["command"]:
            assert cfg.model.backbone == "resnet50" and cfg.method._target_.endswith("DetrMethod")
            assert cfg.model.kind == step["command"].split("method=")[1].split()[0] and cfg.trainer.grad_clip == 0.1
    finetunes = [s["command"] for s in result["plan"] if s["command"] and "method=centernet" in s["command"]]
    assert len(finetunes) == 2 and "pretrain_run=" in finetunes[1]
    text = (tmp_path / "out" / "table4_related_methods.md").read_text()
    assert "not implemented" in text and "68.3" in text and "ResNeXt-101" in text
    assert "CeDiRNet-3DoF (RGB only)" in text
    assert {p.suffix for p in (tmp_path / "out").glob("table4_related_methods.*")} == {".md", ".csv", ".tex"}


def test_table4_scores_a_baseline_checkpoint(tmp_path, vicos_tree):
    from pipeline_helpers import compose_config

    from training.train import run as train_run

    train_run(compose_config("train", [
        "method=heatmap", "model=heatmap_tiny", "model.in_channels=3", "data.channels=rgb", "data=vicos",
        f"dataset_root={vicos_tree.root}", "data.size=64", f"run_dir={tmp_path / 'tiny'}", "trainer.max_steps=1",
        "trainer.num_workers=0",
        "trainer.progress=false", "trainer.tensorboard=false", "data.val=null", "trainer.device=cpu"]))
    checkpoint = tmp_path / "tiny" / "last.pt"
    result = reproduce([f"dataset_root={vicos_tree.root}", f"runs_root={tmp_path / 'runs'}", "table=table4",
                        f"out={tmp_path / 'out'}", f"+checkpoints={{table4_heatmap:'{checkpoint}'}}", "threshold=0.1",
                        "dry_run=true"])
    assert result["rows"] == ["Cloth keypoints (heatmaps)"]
    csv_text = (tmp_path / "out" / "table4_related_methods.csv").read_text()
    line = next(row for row in csv_text.splitlines() if row.startswith("Cloth keypoints"))
    assert line.split(",")[4] != "-"  # P measured


def test_dry_run_without_finished_runs_says_what_is_missing_and_how_to_make_it(tmp_path, vicos_tree, capsys):
    result = reproduce([f"dataset_root={vicos_tree.root}", f"runs_root={tmp_path / 'runs'}", "dry_run=true",
                        f"out={tmp_path / 'out'}", "table=table3"])
    assert result["tables"] == []
    printed = capsys.readouterr().out
    assert "1 of 1 rows of table3 have no checkpoint yet: CeDiRNet-3DoF (RGB-D)" in printed
    assert f"no tables written to {tmp_path / 'out'}" in printed
    assert "2 training run(s) are missing" in printed
    assert f"experiment=pretrain_synthetic dataset_root={vicos_tree.root}" in printed
    assert f"# -> {tmp_path / 'runs' / 'finetune_vicos'}" in printed
    assert (f"python -m pipeline.reproduce table=table3 dataset_root={vicos_tree.root} runs_root={tmp_path / 'runs'}"
            " (without dry_run=true)") in printed


def test_table4_at_cpu_scale_gives_every_method_the_offline_mobilenetv2(tmp_path, vicos_tree):
    """scale=cpu swaps each row's paper-scale model for its method's MobileNetV2 one (the rows
    name ConvNeXt-B, ResNeXt-101 and ResNet-50, none of which has offline weights here)."""
    from pipeline_helpers import compose_config

    result = reproduce([f"dataset_root={vicos_tree.root}", f"runs_root={tmp_path / 'runs'}", "dry_run=true",
                        f"out={tmp_path / 'out'}", "table=table4", "scale=cpu",
                        f"scale.pretraining_data.root={tmp_path / 'no_demo_here'}"])
    commands = [step["command"] for step in result["plan"] if step["command"] is not None]
    assert len(commands) == 2 * 7  # seven rows, each pretrained then fine-tuned
    for command in commands:
        cfg = compose_config("train", command.split()[3:])
        model = OmegaConf.to_container(cfg.model)
        assert "mobilenetv2" in str(model.get("encoder", model.get("backbone"))), command
        assert cfg.data.size == 256 and cfg.data.resize == "short_side"
