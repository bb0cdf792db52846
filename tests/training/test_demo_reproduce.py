"""training.reproduce on the ViCoS-like fixture: the plan (dry run), table assembly from
given checkpoints, and a clear error when the dataset is missing."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from pipeline_helpers import CONF, make_trainer, single_thread  # noqa: F401

from dataset_contract import DatasetError
from training.reproduce import TABLE2, run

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
                        f"out={tmp_path / 'out'}", f"+checkpoints={mapping}", "threshold=0.3"])
    assert result["rows"] == sorted(rows)
    markdown = [p for p in result["tables"] if p.endswith(".md")]
    assert markdown
    text = "".join(Path(path).read_text() for path in markdown)
    assert all(row in text for row in rows)
    results = json.loads((tmp_path / "out" / "results.json").read_text())
    assert set(results[rows[0]]) <= {"test", "novel_cloth", "novel_background", "novel_both"}
    assert "test" in results[rows[0]]
