"""Export DenseRegNet + localizer heatmap to ONNX, for onnxruntime deployment.

``python -m training.export_onnx checkpoint=runs/x/best.pt`` writes ``runs/x/best.onnx``
(see conf/export_onnx.yaml). The graph takes ``image`` (B, C, H, W) float32 (RGB in
[0, 1], depth in [0, 1]), H and W dynamic multiples of 32 (the detector pads every frame
to the network stride first: the model's own padding branch would be frozen at the
traced size), and returns ``direction`` (B, 3, H, W),
``orientation`` (B, 2, H, W) when the model predicts angles, and ``heatmap``
(B, 1, H, W). Peak picking and the angle read-out stay in Python (they are cheap and
data-dependent). ``GraspPointDetector.from_checkpoint(..., backend="onnx")`` runs it.
"""

from __future__ import annotations

from pathlib import Path

import hydra
from omegaconf import DictConfig

from dataset_contract.cli import InputError, check_file, check_given, reports, run_app
from dataset_contract.resources import config_path
from training.checkpoint import CheckpointError
from training.inference import ExportGraph, GraspPointDetector

__all__ = ["ExportGraph", "export_onnx"]


def export_onnx(checkpoint: str | Path, out: str | Path | None = None, localizer: str | None = None,
                localizer_checkpoint: str | None = None, opset: int = 17) -> Path:
    """Write the ONNX graph of a checkpoint; returns its path (default: checkpoint.onnx)."""
    detector = GraspPointDetector.from_checkpoint(checkpoint, device="cpu", localizer=localizer,
                                                  localizer_checkpoint=localizer_checkpoint)
    return detector.export_onnx(Path(out) if out else Path(checkpoint).with_suffix(".onnx"), opset)


USAGE = "python -m training.export_onnx checkpoint=FILE [out=FILE.onnx]"


def check_inputs(cfg: DictConfig) -> None:
    """One line naming a missing or wrong input (InputError), before anything is loaded or written."""
    check_given(cfg, ("checkpoint",), USAGE)
    check_file("checkpoint", cfg.checkpoint, what="checkpoint file")
    if cfg.localizer_checkpoint:
        check_file("localizer_checkpoint", cfg.localizer_checkpoint, what="checkpoint file")
    if cfg.out and Path(str(cfg.out)).is_dir():
        raise InputError(f"out={cfg.out} is a folder; give the .onnx file's name")


def run(cfg: DictConfig) -> Path:
    check_inputs(cfg)
    path = export_onnx(cfg.checkpoint, cfg.out, cfg.localizer_kind, cfg.localizer_checkpoint, int(cfg.opset))
    print(f"[export_onnx] wrote {path}")
    return path


@hydra.main(version_base="1.3", config_path=config_path(), config_name="export_onnx")
@reports("export_onnx", CheckpointError)  # a corrupt or foreign checkpoint: one line naming the file
def main(cfg: DictConfig) -> None:
    run(cfg)


def cli() -> None:
    """``python -m training.export_onnx`` and its console script (pyproject.toml [project.scripts])."""
    run_app("export_onnx", main)


if __name__ == "__main__":
    cli()
