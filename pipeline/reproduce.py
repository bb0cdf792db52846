"""``make reproduce-table2|3|4 VICOS_ROOT=...``: the paper's tables on the real dataset.

For each row of the requested table this trains what is missing (synthetic pretraining,
then ViCoS fine-tuning; finished runs in ``runs_root`` are reused, interrupted ones
resume), predicts on the test split and its novel-object subsets at the training
resolution, evaluates with the evaluation package (768x768, tau 20/10/5 px) and writes
the tables as Markdown, CSV and LaTeX. ``dry_run=true`` only prints the plan and builds
the tables from the runs that already exist; ``checkpoints`` maps a row's run name
(finetune_vicos, no_uncertainty, shared_head, no_angle, rgb_only, no_pretrain,
no_pretrain_rgb; Table IV also table4_deformable_detr, table4_faster_rcnn, table4_heatmap,
table4_detr, table4_centernet) to
an existing checkpoint to use instead of training it.

Table IV (:data:`TABLE4_PAPER`) lists every row of the paper's related-methods table.
The rows with a method here (Deformable DETR, Faster R-CNN, cloth keypoints, DETR, CenterNet,
CeDiRNet-3DoF) are
trained the paper's way: RGB, synthetic pretraining (512x512) then ViCoS fine-tuning
(768x768), 10 + 10 epochs (the paper gives epochs only for CeDiRNet; the baselines get
the same schedule), the paper-scale backbones; the others are listed as "not
implemented: <reason>". It is written in the paper's layout (model, backbone, training
epochs, depth, P, R, F1) next to the paper's F1.

``scale`` (conf/scale/) picks the size of every run: ``paper`` (default) runs the
experiments as they are; ``cpu`` adds the overrides of conf/scale/cpu.yaml to every
pretraining and fine-tuning stage (ImageNet MobileNetV2, short side 256, small time
budgets) and finds or generates the synthetic pretraining set itself
(``scale.pretraining_data``), e.g. for a ViCoS-layout stand-in (docs/standin.md).
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import hydra
from omegaconf import DictConfig, OmegaConf

from dataset_contract import DatasetError
from dataset_contract.cli import InputError, check_file, check_output_folder, reports, run_app
from dataset_contract.io import atomic_write_bytes
from dataset_contract.resources import config_path

RGB = ["model.in_channels=3", "data.channels=rgb"]


@dataclass(frozen=True)
class Row:
    """One table row: the fine-tuning experiment and, when it uses synthetic pretraining,
    the overrides that make the matching pretraining run (same architecture)."""

    name: str
    experiment: str
    pretrain_overrides: tuple[str, ...] | None = ()  # None: no synthetic pretraining
    finetune_overrides: tuple[str, ...] = field(default_factory=tuple)

    @property
    def run_name(self) -> str:
        return next((o.split("=", 1)[1] for o in self.finetune_overrides if o.startswith("name=")), self.experiment)

    @property
    def method(self) -> str:
        return next((o.split("=", 1)[1] for o in self.finetune_overrides if o.startswith("method=")), "cedirnet")

    def at_scale(self, models: Mapping[str, str]) -> Row:
        """This row with its method's model at a scale (``models``: method -> conf/model
        option, e.g. MobileNetV2 at CPU scale); a method the scale does not name keeps its own."""
        model = models.get(self.method)
        if model is None:
            return self

        def swap(overrides: Sequence[str]) -> tuple[str, ...]:
            return tuple(f"model={model}" if o.startswith("model=") else o for o in overrides)

        pretrain = None if self.pretrain_overrides is None else swap(self.pretrain_overrides)
        return Row(self.name, self.experiment, pretrain, swap(self.finetune_overrides))

    @property
    def pretrain_name(self) -> str:
        return "pretrain_synthetic" if self.run_name == "finetune_vicos" else f"pretrain_{self.run_name}"


@dataclass(frozen=True)
class PaperRow:
    """One row of the paper's Table IV: what the paper trained, its F1, and either the
    Row that reproduces it here or why it is not implemented."""

    model: str
    backbone: str
    paper_f1: float | None  # percent; None: not in REFERENCE.md section 6
    row: Row | None = None
    depth: bool = False
    epochs: str = "10 + 10"  # synthetic pretraining + real fine-tuning epochs ("-": not trained here)
    left_out: str = ""  # why there is no implementation (row None)
    display: str = ""  # the Model cell, when it differs from the row's name

    @property
    def label(self) -> str:
        return self.display or (self.row.name if self.row is not None else self.model)


def method_row(name: str, run_name: str, method: str, model: str) -> Row:
    """A Table IV baseline: RGB, pretraining on synthetic then fine-tuning on ViCoS (768x768),
    the same experiments as CeDiRNet's with the method and its paper-scale model swapped in."""
    common = (f"method={method}", f"model={model}", *RGB)
    return Row(name, "finetune_vicos", common, (*common, f"name={run_name}"))


FULL = Row("CeDiRNet-3DoF (RGB-D)", "finetune_vicos")
RGB_ONLY = Row("RGB only", "rgb_only", tuple(RGB))
TABLE2 = (
    FULL,
    Row("w/o uncertainty weighting", "no_uncertainty", ("loss.uncertainty_weighting=false",)),
    Row("w/o separate 3-DoF head", "shared_head", ("model.separate_heads=false",)),
    Row("w/o angle regression", "no_angle", ("model.predict_angle=false",)),
    RGB_ONLY,
    Row("w/o synthetic pretraining (RGB-D)", "no_pretrain", None),
    Row("w/o synthetic pretraining (RGB)", "no_pretrain", None, (*RGB, "name=no_pretrain_rgb")),
)
#: The paper's Table IV (REFERENCE.md section 6, RGB, F1 at 20 px), best first, then ours.
#: REFERENCE.md names no backbone for the DETR rows: they use their papers' ResNet-50.
TABLE4_PAPER: tuple[PaperRow, ...] = (
    PaperRow("DINO", "-", 72.7, left_out="no maintained pip library (MMDetection and detrex are frameworks of their "
                                         "own, not in this environment)"),
    PaperRow("Deformable DETR", "ResNet-50", 71.6,
             method_row("Deformable DETR (corner boxes)", "table4_deformable_detr", "deformable_detr",
                        "deformable_detr_resnet50")),
    PaperRow("Faster R-CNN", "ResNeXt-101 32x8d FPN", 68.3,
             method_row("Faster R-CNN (corner boxes)", "table4_faster_rcnn", "faster_rcnn", "faster_rcnn_resnext101")),
    PaperRow("Cloth keypoints (heatmaps)", "ConvNeXt-B", 65.7,
             method_row("Cloth keypoints (heatmaps)", "table4_heatmap", "heatmap", "heatmap_convnext_base")),
    PaperRow("DETR", "ResNet-50", 61.2,
             method_row("DETR (corner boxes)", "table4_detr", "detr", "detr_resnet50")),
    PaperRow("CenterNet++", "-", 49.4, left_out="a keypoint-triplet detector with research code only, no maintained "
                                                "library; the CenterNet row covers the family"),
    PaperRow("YOLOv7", "-", 48.3, left_out="GPL-3.0 code distributed as scripts, no maintained library with a "
                                           "compatible licence"),
    PaperRow("P2PNet", "-", 46.2, left_out="crowd-counting point regressor with research code only, no maintained "
                                           "library"),
    PaperRow("CenterNet", "ConvNeXt-B", 30.6,
             method_row("CenterNet (heatmap + offset)", "table4_centernet", "centernet", "centernet_convnext_base")),
    PaperRow("PET", "-", 22.2, left_out="crowd-counting point-query transformer with research code only, no "
                                        "maintained library"),
    PaperRow("CeDiRNet-3DoF", "ConvNeXt-B", 78.0, RGB_ONLY, display="CeDiRNet-3DoF (RGB only)"),
    PaperRow("CeDiRNet-3DoF", "ConvNeXt-B", 81.4, FULL, depth=True),
)
TABLE4 = tuple(r.row for r in TABLE4_PAPER if r.row is not None)
TABLES: dict[str, tuple[Row, ...]] = {"table2": TABLE2, "table3": (FULL,), "table4": TABLE4}
#: The splits each table is evaluated on (conf/split names).
SPLITS = ("test", "novel_cloth", "novel_background", "novel_both")


def check_dataset(root: Path) -> None:
    if not root.is_dir() or not any(root.glob("**/annotations.json")):
        raise DatasetError(root, "the ViCoS Towel Dataset is not there (no annotations.json found). Download it "
                                 "and pass its folder: make reproduce-table2 VICOS_ROOT=/path/to/vicos_towels")


def run_finished(run_dir: Path) -> bool:
    from training.checkpoint import CheckpointError, load_checkpoint

    try:
        return bool(load_checkpoint(run_dir / "last.pt").get("finished", False))
    except CheckpointError:
        return False


def plan_row(row: Row, runs_root: Path, dataset_root: Path, extra: Sequence[str],
             pretrain_extra: Sequence[str] = (), finetune_extra: Sequence[str] = ()) -> list[tuple[Path, list[str]]]:
    """(run_dir, train overrides) for each stage of a row, pretraining first.

    Overrides in order (the last of a key wins): the experiment, the dataset, the scale's
    stage overrides (``pretrain_extra`` / ``finetune_extra``), ``extra`` (the user's
    train_overrides), the row's own, then the run's name and folder."""
    stages = []
    finetune = [f"experiment={row.experiment}", f"dataset_root={dataset_root}", *finetune_extra, *extra,
                *row.finetune_overrides]
    if row.pretrain_overrides is not None:
        pretrain_dir = runs_root / row.pretrain_name
        stages.append((pretrain_dir, ["experiment=pretrain_synthetic", f"dataset_root={dataset_root}",
                                      *pretrain_extra, *extra, *row.pretrain_overrides,
                                      f"name={row.pretrain_name}", f"run_dir={pretrain_dir}"]))
        finetune.append(f"pretrain_run={pretrain_dir}")
    run_dir = runs_root / row.run_name
    stages.append((run_dir, [*finetune, f"run_dir={run_dir}"]))
    return stages


def dataset_size(root: Path) -> int:
    """Finished samples of a simgen dataset (its manifest's count; 0 when there is none)."""
    from dataset_contract.reader import MANIFEST_FILE, read_json

    try:
        return int(read_json(root / MANIFEST_FILE).get("num_samples") or 0)
    except (DatasetError, AttributeError, TypeError, ValueError):
        return 0


def pretraining_root(spec: DictConfig) -> tuple[Path, bool]:
    """(the synthetic pretraining set of ``scale.pretraining_data``, whether it is ready):
    ``root`` (e.g. the demo's training set) when it holds at least ``n`` samples, else
    ``fallback``, ready when it does."""
    for candidate in (Path(spec.root), Path(spec.fallback)):
        if dataset_size(candidate) >= int(spec.n):
            return candidate, True
    return Path(spec.fallback), False


def ensure_pretraining_data(spec: DictConfig) -> Path:
    """Generate ``scale.pretraining_data`` into its fallback folder unless a ready set exists
    (simgen resumes an interrupted run); returns the set's folder."""
    root, ready = pretraining_root(spec)
    if not ready:
        from pipeline.stages import generate

        print(f"[reproduce] generating the synthetic pretraining set: {spec.n} images -> {root}", flush=True)
        generate(root, int(spec.n), int(spec.seed), int(spec.workers), list(spec.overrides))
    return root


def best_checkpoint(run_dir: Path) -> Path:
    return run_dir / "best.pt" if (run_dir / "best.pt").is_file() else run_dir / "last.pt"


def evaluate_checkpoint(checkpoint: Path, dataset_root: Path, splits: Sequence[str], eval_size, device: str,
                        threshold: float | None, batch_size: int) -> dict[str, dict[str, Any]]:
    """{split: results} of one checkpoint (predictions at the checkpoint's training size)."""
    from evaluation import evaluate_predictions
    from training.data import TowelDataset
    from training.distributed import pick_device
    from training.inference import GraspPointDetector, predict_dataset

    device = str(pick_device(device))  # "auto": the GPU when there is one
    detector = GraspPointDetector.from_checkpoint(checkpoint, device=device)  # any method (its config says)
    threshold = detector.threshold if threshold is None else threshold
    results = {}
    for split in splits:
        try:
            dataset = TowelDataset(dataset_root, split=split, size=detector.size, channels=detector.channels,
                                   max_depth_m=detector.max_depth_m, depth_encoding=detector.depth_encoding,
                                   with_targets=False, resize=detector.resize)
        except DatasetError as exc:
            if "selects no samples" in str(exc):
                continue
            raise
        predictions = predict_dataset(detector.model, detector.method, dataset, device, batch_size=batch_size,
                                      threshold=threshold / 4)
        results[split] = evaluate_predictions(dataset.samples, predictions, eval_size=eval_size,
                                              score_threshold=threshold, eval_resize=detector.resize)
    return results


def assemble_tables(table: str, results: dict[str, dict[str, dict[str, Any]]], out: Path) -> list[Path]:
    """Write the paper-style table(s) for ``table`` from {row: {split: results}}."""
    from evaluation.tables import FORMATS, ablation_table, methods_table, related_methods_table, tag_table

    tables = {}
    test_runs = {row: by_split["test"] for row, by_split in results.items() if "test" in by_split}
    if table == "table4":  # every paper row, with or without results
        tables["table4_related_methods"] = related_methods_table([
            {"model": p.label, "backbone": p.backbone, "epochs": p.epochs if p.row is not None else "-",
             "depth": p.depth, "paper_f1": p.paper_f1,
             "results": test_runs.get(p.row.name) if p.row is not None else None,
             "note": f"not implemented: {p.left_out}" if p.row is None else
             ("" if p.row.name in test_runs else "not trained yet")} for p in TABLE4_PAPER])
    if not test_runs and not tables:
        return []
    if table == "table2":
        tables["table2_ablation"] = ablation_table(test_runs)
    if table == "table3":
        tables["table3_tags"] = tag_table(test_runs)
        subsets = {f"{row} / {split}": r for row, by_split in results.items() for split, r in by_split.items()}
        tables["table3_subsets"] = ablation_table(subsets)
    if table == "table4" and test_runs:
        tables["table4_methods"] = methods_table(test_runs)
    paths = []
    for stem, content in tables.items():
        for suffix, fmt in FORMATS.items():
            path = out / f"{stem}.{suffix}"
            atomic_write_bytes(path, content.render(fmt).encode())
            paths.append(path)
    return paths


def check_inputs(cfg: DictConfig) -> dict[str, str]:
    """The table, the dataset and every given checkpoint, before anything is trained or
    written; returns ``checkpoints`` as a plain dict. Raises InputError or DatasetError."""
    if cfg.table not in TABLES:
        raise InputError(f"table={cfg.table!r}: choose one of {', '.join(sorted(TABLES))}")
    check_dataset(Path(cfg.dataset_root))
    check_output_folder("out", cfg.out)
    check_output_folder("runs_root", cfg.runs_root)
    checkpoints = OmegaConf.to_container(cfg.checkpoints, resolve=True) or {}
    rows = [r.run_name for r in TABLES[cfg.table]]
    unknown = sorted(set(checkpoints) - set(rows))
    if unknown:
        raise InputError(f"checkpoints: unknown row(s) {', '.join(unknown)}; rows of {cfg.table}: {', '.join(rows)}")
    for run_name, path in checkpoints.items():
        check_file(f"checkpoints.{run_name}", path, what="checkpoint file")
    return {str(k): str(v) for k, v in checkpoints.items()}


def missing_runs_report(cfg: DictConfig, plan: Sequence[dict[str, Any]], results: dict[str, Any],
                        paths: Sequence[Path]) -> list[str]:
    """What a run left undone, in lines to print: the rows without results, the runs they
    lack and the commands that produce them (one per run, or the whole table at once)."""
    missing = [step for step in plan if step.get("run_dir") and not step["finished"]]
    rows = [row.name for row in TABLES[cfg.table] if row.name not in results]
    if not rows:
        return []
    lines = [f"[reproduce] {len(rows)} of {len(TABLES[cfg.table])} rows of {cfg.table} have no checkpoint yet: "
             + "; ".join(rows)]
    if not paths:
        lines.append(f"[reproduce] no tables written to {cfg.out}: no row of {cfg.table} has a checkpoint")
    elif cfg.table != "table4":
        lines.append(f"[reproduce] the tables in {cfg.out} leave those rows out")
    if missing:
        lines.append(f"[reproduce] {len(missing)} training run(s) are missing; each is made by:")
        lines += [f"  {step['command']}    # -> {step['run_dir']}" for step in missing]
        overrides = [f"table={cfg.table}", f"dataset_root={cfg.dataset_root}"]
        if cfg.scale.name != "paper":
            overrides.append(f"scale={cfg.scale.name}")
        if cfg.runs_root != "runs":
            overrides.append(f"runs_root={cfg.runs_root}")
        if list(cfg.train_overrides):
            overrides.append("'train_overrides=[" + ",".join(f'"{o}"' for o in cfg.train_overrides) + "]'")
        lines.append("[reproduce] or all of them, then the tables: python -m pipeline.reproduce " + " ".join(overrides)
                     + (" (without dry_run=true)" if cfg.dry_run else ""))
    return lines


def run(cfg: DictConfig) -> dict[str, Any]:
    from hydra import compose

    from evaluation.evaluator import json_safe

    checkpoints = check_inputs(cfg)
    dataset_root, runs_root, out = Path(cfg.dataset_root), Path(cfg.runs_root), Path(cfg.out)
    plan: list[dict[str, Any]] = []
    results: dict[str, dict[str, dict[str, Any]]] = {}
    if cfg.table == "table4":
        for paper in TABLE4_PAPER:
            if paper.row is None:
                plan.append({"row": paper.model, "run_dir": None, "finished": False,
                             "command": None, "not_implemented": paper.left_out})
                print(f"[reproduce] SKIP  {paper.model} (paper F1 {paper.paper_f1}): not implemented: "
                      f"{paper.left_out}")
    scale = cfg.scale
    pretrain_extra, finetune_extra = list(scale.pretrain), list(scale.finetune)
    data_spec = scale.get("pretraining_data")
    if data_spec is not None:
        data_root, ready = pretraining_root(data_spec)
        print(f"[reproduce] scale={scale.name}: synthetic pretraining on {data_root} "
              + (f"({dataset_size(data_root)} images)" if ready else f"(to be generated: {data_spec.n} images)"))
        pretrain_extra.append(f"synthetic_root={data_root}")
    for row in TABLES[cfg.table]:
        checkpoint = Path(checkpoints[row.run_name]) if row.run_name in checkpoints else None
        if checkpoint is None:
            stages = plan_row(row.at_scale(scale.get("models") or {}), runs_root, dataset_root,
                              list(cfg.train_overrides), pretrain_extra, finetune_extra)
            for run_dir, overrides in stages:
                done = run_finished(run_dir)
                plan.append({"row": row.name, "run_dir": str(run_dir), "finished": done,
                             "command": "python -m training " + " ".join(overrides)})
                print(f"[reproduce] {'done ' if done else 'TODO '} {plan[-1]['command']}")
                if not done and not cfg.dry_run:
                    from training.train import run as train_run

                    if data_spec is not None and overrides[0] == "experiment=pretrain_synthetic":
                        ensure_pretraining_data(data_spec)
                    train_run(compose(config_name="train", overrides=overrides))
            checkpoint = best_checkpoint(stages[-1][0])
        if not checkpoint.is_file():
            print(f"[reproduce] {row.name}: no checkpoint yet ({checkpoint}); row left out")
            continue
        results[row.name] = evaluate_checkpoint(checkpoint, dataset_root, list(cfg.splits),
                                                tuple(cfg.eval_size) if cfg.eval_size else None, cfg.device,
                                                cfg.threshold, int(cfg.batch_size))
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(out / "plan.json", json.dumps(plan, indent=1).encode())
    atomic_write_bytes(out / "results.json", json.dumps(json_safe(results), indent=1).encode())
    paths = assemble_tables(cfg.table, results, out)
    for path in paths:
        if path.suffix == ".md":
            print(path.read_text())
    for line in missing_runs_report(cfg, plan, results, paths):
        print(line)
    return {"plan": plan, "tables": [str(p) for p in paths], "rows": sorted(results)}


@hydra.main(version_base="1.3", config_path=config_path(), config_name="reproduce")
@reports("reproduce", DatasetError)
def main(cfg: DictConfig) -> None:
    run(cfg)


def cli() -> None:
    """``python -m pipeline.reproduce`` and its console script (pyproject.toml [project.scripts])."""
    run_app("reproduce", main)


if __name__ == "__main__":
    cli()
