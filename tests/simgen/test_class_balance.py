"""Aim weights that even out the classes a set reaches (simgen.class_balance)."""

from __future__ import annotations

import pytest

from simgen.class_balance import MAX_WEIGHT_RATIO, balance_target_weights, reached_shares

CLASSES = ("easy", "spill", "hard")


def test_weights_even_out_the_reached_classes():
    """'easy' always lands; half of 'spill' lands, a fifth in 'easy'; 'hard' lands a quarter of
    the time, else in none of them: uniform aim over-fills 'easy' and starves 'hard'."""
    landings = {"easy": {"easy": 10}, "spill": {"spill": 5, "easy": 2, "other": 3}, "hard": {"hard": 2, "other": 6}}
    uniform = reached_shares({c: 1.0 for c in CLASSES}, landings, CLASSES)
    assert uniform["easy"] == pytest.approx(0.4) and uniform["hard"] == pytest.approx(1 / 12)
    weights = balance_target_weights(landings, CLASSES)
    shares = reached_shares(weights, landings, CLASSES)
    assert shares["easy"] == pytest.approx(shares["spill"], rel=1e-4) == pytest.approx(shares["hard"], rel=1e-4)
    # closed form: w_easy + 0.2 w_spill = 0.5 w_spill = 0.25 w_hard
    assert weights == pytest.approx({"easy": 1.0, "spill": 1 / 0.3, "hard": 2 / 0.3}, rel=1e-4)


def test_a_class_that_is_never_reached_is_capped_not_given_everything():
    weights = balance_target_weights({"easy": {"easy": 4}, "spill": {"spill": 4}, "hard": {"other": 4}}, CLASSES)
    assert max(weights.values()) / min(weights.values()) == pytest.approx(MAX_WEIGHT_RATIO)


def test_a_class_never_aimed_at_is_named():
    with pytest.raises(ValueError, match="'hard'"):
        balance_target_weights({"easy": {"easy": 4}, "spill": {"spill": 4}}, CLASSES)
