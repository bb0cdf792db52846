"""Benchmark: evaluating the paper's test split size with the full score-threshold sweep.

Workload: 2,880 images (1920x1080, evaluated at 768x768), 4 ground-truth corners and 50
scored predictions each (144,000 predictions, all scores distinct), taus 5/10/20 px,
AP at 2/4/8 px, tag breakdown, the per-image-averaged sweep on a 1,000-threshold grid and
the pooled sweep at every one of the 144,000 distinct scores. One core (BLAS/OpenMP
threads pinned to 1 before numpy is imported).

Method: one warm-up, then REPEATS timed runs of process()+evaluate(); the median is
reported. The reference is the plain loop one would write first: for every sweep
threshold, for every image, drop predictions below it and re-run the Hungarian matching
at each tau. It is far too slow to run over all 1,000 grid thresholds, so it runs on
REFERENCE_THRESHOLDS of them and its time is extrapolated linearly to 1,000 (labelled
as such; the pooled sweep over 144,000 thresholds would cost 144x more again and is not
included in the extrapolation). The benchmark also checks that both give the same F1 at
the sampled thresholds.

    .venv/bin/python benchmarks/bench_evaluation.py
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from scipy.optimize import linear_sum_assignment  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from dataset_contract.predictions import ImagePrediction  # noqa: E402
from dataset_contract.tags import parse_tags  # noqa: E402
from evaluation import CornerEvaluator  # noqa: E402

N_IMAGES, N_CORNERS, N_PREDICTIONS = 2880, 4, 50
IMAGE_SIZE, EVAL_SIZE = (1920, 1080), (768, 768)
TAUS = (5.0, 10.0, 20.0)
REPEATS = 3
REFERENCE_THRESHOLDS = 4
CLOTHS = ("checkered_rag_small", "cotton_napkin", "big_towel", "linen_rag")


def make_workload(seed: int = 0):
    rng = np.random.default_rng(seed)
    samples, predictions = [], {}
    for i in range(N_IMAGES):
        corners = rng.uniform(50, [1870, 1030], (N_CORNERS, 2))
        theta = rng.uniform(-np.pi, np.pi, N_CORNERS)
        outer = corners - 30 * np.column_stack([np.sin(theta), np.cos(theta)])
        key = f"bg=festive_tablecloth/cloth={CLOTHS[i % 4]}/rgb/image_{i:04d}_view{i % 20}_ls{i % 8}_camera0.jpg"
        samples.append({"key": key, "points": np.hstack([corners, outer]), "tags": parse_tags(key),
                        "image_size": IMAGE_SIZE})
        hits = corners + rng.normal(0, 12, corners.shape)
        clutter = rng.uniform(0, IMAGE_SIZE, (N_PREDICTIONS - N_CORNERS, 2))
        scores = np.r_[rng.uniform(0.4, 1.0, N_CORNERS), rng.uniform(0.0, 0.7, N_PREDICTIONS - N_CORNERS)]
        angles = np.r_[theta + rng.normal(0, 0.1, N_CORNERS), rng.uniform(-np.pi, np.pi, N_PREDICTIONS - N_CORNERS)]
        predictions[key] = ImagePrediction(points=np.vstack([hits, clutter]), scores=scores, angles=angles)
    return samples, predictions


def run_evaluator(samples, predictions):
    evaluator = CornerEvaluator(thresholds_px=TAUS, eval_size=EVAL_SIZE, max_sweep_thresholds=1000)
    for sample in samples:
        evaluator.process(sample, predictions[sample["key"]])
    return evaluator.evaluate()


def reference_f1_at(samples, predictions, threshold: float) -> dict[float, float]:
    """Plain loop: filter, scale, Hungarian per image and tau, average per-image F1."""
    sx, sy = EVAL_SIZE[0] / IMAGE_SIZE[0], EVAL_SIZE[1] / IMAGE_SIZE[1]
    totals = dict.fromkeys(TAUS, 0.0)
    for sample in samples:
        p = predictions[sample["key"]]
        gt = [(x * sx, y * sy) for x, y in sample["points"][:, :2].tolist()]
        pr = [(x * sx, y * sy) for (x, y), s in zip(p.points.tolist(), p.scores.tolist()) if s >= threshold]
        for tau in TAUS:
            if gt and pr:
                cost = [[((g[0] - q[0]) ** 2 + (g[1] - q[1]) ** 2) ** 0.5 for q in pr] for g in gt]
                gate = (min(len(gt), len(pr)) + 1) * (tau + 1)
                gated = [[c if c <= tau else gate for c in row] for row in cost]
                rows, cols = linear_sum_assignment(gated)
                tp = sum(1 for r, c in zip(rows, cols) if cost[r][c] <= tau)
            else:
                tp = 0
            total = len(pr) + len(gt)
            totals[tau] += 2 * tp / total if total else 1.0
    return {tau: v / len(samples) for tau, v in totals.items()}


def main() -> None:
    samples, predictions = make_workload()
    run_evaluator(samples, predictions)  # warm-up
    times, results = [], None
    for _ in range(REPEATS):
        start = time.perf_counter()
        results = run_evaluator(samples, predictions)
        times.append(time.perf_counter() - start)
    ours = statistics.median(times)
    curve = results["curves"]["pr@20px"]
    n_grid = len(curve["threshold"])
    picks = np.linspace(0, len(curve["threshold"]) - 1, REFERENCE_THRESHOLDS).round().astype(int)
    full_curve = results["curves"]["pr@20px"]
    start = time.perf_counter()
    max_diff = 0.0
    for j in picks:
        ref = reference_f1_at(samples, predictions, full_curve["threshold"][j])
        max_diff = max(max_diff, abs(ref[20.0] - full_curve["f1"][j]))
    per_threshold = (time.perf_counter() - start) / len(picks)
    grid_size = 1000
    extrapolated = per_threshold * grid_size
    print(f"workload: {N_IMAGES} images x {N_CORNERS} corners x {N_PREDICTIONS} predictions, taus {TAUS}, "
          f"eval {EVAL_SIZE[0]}x{EVAL_SIZE[1]}, one thread")
    print(f"sweep: per-image grid {grid_size} thresholds (curve kept at {n_grid} points), pooled at "
          f"{N_IMAGES * N_PREDICTIONS} distinct scores; AP at 2/4/8 px; tag breakdown")
    print(f"evaluator (process + evaluate), median of {REPEATS}: {ours:.3f} s   "
          f"[runs: {', '.join(f'{t:.3f}' for t in times)}]   target < 5 s")
    print(f"reference plain loop: {per_threshold:.3f} s per threshold, measured on {len(picks)} thresholds")
    print(f"reference EXTRAPOLATED to the {grid_size}-threshold grid: {extrapolated:.0f} s "
          f"(pooled sweep not included)")
    print(f"ratio reference / evaluator: {extrapolated / ours:.0f}x   "
          f"(one threshold of the reference alone: {per_threshold / ours:.2f}x the full evaluator)")
    print(f"max |F1@20px evaluator - reference| at the sampled thresholds: {max_diff:.2e}")
    print(f"F1@20px {results['metrics']['f1@20px']:.4f}, best {results['metrics']['best_f1@20px']:.4f} at "
          f"s={results['metrics']['best_f1_threshold@20px']:.3f}, AP@8px {results['metrics']['ap@8px']:.4f}")


if __name__ == "__main__":
    main()
