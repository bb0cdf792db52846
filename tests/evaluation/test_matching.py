"""Matching: hand-computed cases and the matroid sweep against brute force."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from evaluation.matching import greedy_rank_flags, greedy_score_matching, match_one_to_one, pairwise_distances


def brute_force_max_matching(valid: np.ndarray) -> int:
    """Largest number of disjoint (gt, pred) pairs, by trying every assignment."""
    n_gt, n_pred = valid.shape
    best = 0
    for choice in itertools.product(range(-1, n_pred), repeat=n_gt):
        used = [c for c in choice if c >= 0]
        if len(used) == len(set(used)) and all(valid[g, c] for g, c in enumerate(choice) if c >= 0):
            best = max(best, len(used))
    return best


def test_pairwise_distances_shapes_and_values():
    d = pairwise_distances(np.array([[0.0, 0.0], [3.0, 4.0]]), np.array([[0.0, 0.0], [6.0, 8.0], [3.0, 0.0]]))
    assert d.shape == (2, 3)
    np.testing.assert_allclose(d, [[0, 10, 3], [5, 5, 4]])
    assert pairwise_distances(np.zeros((0, 2)), np.zeros((4, 2))).shape == (0, 4)


def test_match_one_to_one_simple():
    d = pairwise_distances(np.array([[0.0, 0.0], [10.0, 0.0]]), np.array([[9.0, 0.0], [1.0, 0.0], [50.0, 50.0]]))
    gi, pi = match_one_to_one(d, 5.0)
    assert sorted(zip(gi.tolist(), pi.tolist())) == [(0, 1), (1, 0)]


def test_match_keeps_the_most_matches_over_a_shorter_total():
    # Raw Hungarian would take A-p (1) + B-q (8 > tau) = 9 and then drop B-q: one match.
    # Gated: A-q (4.9) + B-p (4.9) are both within tau = 5: two matches.
    d = np.array([[1.0, 4.9], [4.9, 8.0]])
    gi, pi = match_one_to_one(d, 5.0)
    assert sorted(zip(gi.tolist(), pi.tolist())) == [(0, 1), (1, 0)]


def test_match_among_maximal_takes_the_shortest():
    # Two predictions near one corner: the nearer one is the match.
    d = pairwise_distances(np.array([[10.0, 10.0]]), np.array([[12.0, 10.0], [10.0, 11.0]]))
    gi, pi = match_one_to_one(d, 5.0)
    assert gi.tolist() == [0] and pi.tolist() == [1]


@pytest.mark.parametrize("shape", [(0, 3), (3, 0), (0, 0)])
def test_match_empty(shape):
    gi, pi = match_one_to_one(np.zeros(shape), 5.0)
    assert len(gi) == len(pi) == 0
    assert greedy_rank_flags(np.zeros(shape), 5.0).shape == (shape[1],)


def test_match_nothing_within_tau():
    gi, pi = match_one_to_one(np.array([[6.0, 7.0]]), 5.0)
    assert len(gi) == 0


def test_greedy_rank_equals_brute_force_on_every_prefix():
    rng = np.random.default_rng(3)
    for _ in range(200):
        n_gt, n_pred = rng.integers(0, 4), rng.integers(0, 6)
        d = rng.uniform(0, 10, (n_gt, n_pred))
        flags = greedy_rank_flags(d, 4.0)
        for k in range(n_pred + 1):
            assert flags[:k].sum() == brute_force_max_matching(d[:, :k] <= 4.0)
        gi, _ = match_one_to_one(d, 4.0)
        assert len(gi) == flags.sum()


def test_greedy_score_matching_hand_case():
    # gt0 at 0, gt1 at 3; p0 (most confident) at 1.5 takes gt0 (tie, first index); p1 at 0
    # can still take gt1 (distance 3 <= 4); p2 at 0 finds both taken.
    d = pairwise_distances(np.array([[0.0, 0.0], [3.0, 0.0]]), np.array([[1.5, 0.0], [0.0, 0.0], [0.0, 0.0]]))
    assert greedy_score_matching(d, 4.0).tolist() == [True, True, False]
    assert greedy_score_matching(d, 2.0).tolist() == [True, False, False]
