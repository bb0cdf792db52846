"""One-to-one matching of predicted corners to ground-truth corners within a tolerance.

Definition used everywhere in this package: at tolerance tau a prediction may only be
matched to a ground-truth corner at most tau pixels away (Euclidean, evaluation pixels);
among all one-to-one assignments we take one with the MOST matches, and among those the
smallest total distance. This is the Hungarian algorithm
(:func:`scipy.optimize.linear_sum_assignment`) on distances whose gated (> tau) entries
cost more than any full set of valid matches could, so a valid match is never traded for
a shorter one. (A plain Hungarian on raw distances, then dropping pairs over tau, can
lose a match when a long and a short pair compete; the gated cost cannot.)

The matched count is a matroid rank (a transversal matroid over the predictions), which
is what makes the score-threshold sweep cheap: :func:`greedy_rank_flags` adds predictions
in descending score order and flags those that raise the maximum matching size; the
number of flagged predictions with score >= s IS the matched count at threshold s, for
every s at once, with no re-matching per threshold.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment


def pairwise_distances(gt_xy: np.ndarray, pred_xy: np.ndarray) -> np.ndarray:
    """(G, 2) and (P, 2) pixel points -> (G, P) Euclidean distances in pixels."""
    gt_xy = np.asarray(gt_xy, dtype=np.float64).reshape(-1, 2)
    pred_xy = np.asarray(pred_xy, dtype=np.float64).reshape(-1, 2)
    diff = gt_xy[:, None, :] - pred_xy[None, :, :]
    return np.sqrt((diff * diff).sum(-1))


def match_one_to_one(distances: np.ndarray, tau: float) -> tuple[np.ndarray, np.ndarray]:
    """Maximum-cardinality, then minimum-distance one-to-one matching within ``tau``.

    ``distances`` is (G, P); returns (gt_index, pred_index) int arrays of equal length,
    every pair at distance <= tau.
    """
    distances = np.asarray(distances, dtype=np.float64)
    empty = np.zeros(0, dtype=np.intp)
    if distances.size == 0:
        return empty, empty
    valid = distances <= tau
    rows = np.flatnonzero(valid.any(axis=1))
    cols = np.flatnonzero(valid.any(axis=0))
    if len(rows) == 0:
        return empty, empty
    sub = distances[np.ix_(rows, cols)]
    sub_valid = valid[np.ix_(rows, cols)]
    # Any invalid entry costs more than min(G, P) valid ones together (each <= tau).
    gate = (min(sub.shape) + 1) * (float(tau) + 1.0)
    cost = np.where(sub_valid, sub, gate)
    r, c = linear_sum_assignment(cost)
    keep = sub_valid[r, c]
    return rows[r[keep]], cols[c[keep]]


def greedy_rank_flags(distances: np.ndarray, tau: float) -> np.ndarray:
    """Flags (P,) bool: prediction j raises the maximum matching size of predictions 0..j.

    Columns of ``distances`` (G, P) must be in descending score order. Kuhn's augmenting
    path search from each new prediction; exact because a maximum matching of the
    prefix plus one new prediction grows iff an augmenting path starts at that prediction.
    """
    distances = np.asarray(distances, dtype=np.float64)
    n_gt, n_pred = distances.shape
    flags = np.zeros(n_pred, dtype=bool)
    if n_gt == 0 or n_pred == 0:
        return flags
    valid = distances <= tau
    candidates = np.flatnonzero(valid.any(axis=0))
    if len(candidates) == 0:
        return flags
    neighbours = {int(j): np.flatnonzero(valid[:, j]).tolist() for j in candidates}
    gt_owner = [-1] * n_gt  # prediction matched to each ground truth, -1 when free

    def augment(j: int, seen: set[int]) -> bool:
        for g in neighbours[j]:
            if g in seen:
                continue
            seen.add(g)
            if gt_owner[g] < 0 or augment(gt_owner[g], seen):
                gt_owner[g] = j
                return True
        return False

    matched = 0
    for j in candidates.tolist():
        if matched == n_gt:
            break
        if augment(j, set()):
            flags[j] = True
            matched += 1
    return flags


def greedy_score_matching(distances: np.ndarray, tau: float) -> np.ndarray:
    """COCO-style greedy matching for average precision: flags (P,) of true positives.

    Columns of ``distances`` (G, P) must be in descending score order; each prediction in
    turn takes the nearest still-free ground truth within ``tau``. This is the keypoint
    AP convention (a confident detection is never given up for a later one), unlike
    :func:`match_one_to_one`, which maximises the match count.
    """
    distances = np.asarray(distances, dtype=np.float64)
    n_gt, n_pred = distances.shape
    flags = np.zeros(n_pred, dtype=bool)
    if n_gt == 0 or n_pred == 0:
        return flags
    masked = np.where(distances <= tau, distances, np.inf)
    candidates = np.flatnonzero(np.isfinite(masked).any(axis=0))
    free = np.ones(n_gt, dtype=bool)
    for j in candidates.tolist():
        column = np.where(free, masked[:, j], np.inf)
        g = int(np.argmin(column))
        if np.isfinite(column[g]):
            free[g] = False
            flags[j] = True
            if not free.any():
                break
    return flags
