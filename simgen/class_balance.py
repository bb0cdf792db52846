"""Aim weights that even out the configuration classes a simgen set *reaches*.

The recipes reach some classes far less often than others (a fold in quarters lands as a
fold in half, a crumple as a neat tuck), and a miss lands in some other class. Aiming at
the ten classes uniformly therefore gives a set where the hard classes are rare and the
classes misses fall into are common. Given where the samples aimed at each class landed
(a dataset card counts that from meta), the weights under which every class is reached
equally often follow from a small fixed-point problem: the share of class j is
sum_k w_k P(j | aimed at k) / sum_k w_k, and each weight is scaled until the shares agree.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from dataset_contract.configurations import CONFIGURATION_CLASSES

#: No class is aimed at more than this many times as often as the least aimed one: a class the
#: recipes (almost) never reach would otherwise absorb every sample.
MAX_WEIGHT_RATIO = 20.0


def landing_matrix(landings: Mapping[str, Mapping[str, int]], classes: Sequence[str]) -> np.ndarray:
    """P (K, K + 1): row k is where samples aimed at class k landed (the last column: none of ``classes``)."""
    matrix = np.zeros((len(classes), len(classes) + 1))
    for k, aimed in enumerate(classes):
        counts = landings.get(aimed) or {}
        total = sum(counts.values())
        if total == 0:
            raise ValueError(f"no sample aimed at {aimed!r}: its landing is unknown")
        for landed, n in counts.items():
            matrix[k, classes.index(landed) if landed in classes else len(classes)] += n / total
    return matrix


def reached_shares(weights: Mapping[str, float], landings: Mapping[str, Mapping[str, int]],
                   classes: Sequence[str] = CONFIGURATION_CLASSES) -> dict[str, float]:
    """Expected share of each class (and ``other``) in a set aimed with ``weights``."""
    w = np.array([float(weights.get(name, 0.0)) for name in classes])
    shares = (w / w.sum()) @ landing_matrix(landings, classes)
    return {**{name: float(s) for name, s in zip(classes, shares)}, "other": float(shares[-1])}


def balance_target_weights(landings: Mapping[str, Mapping[str, int]],
                           classes: Sequence[str] = CONFIGURATION_CLASSES,
                           iterations: int = 500) -> dict[str, float]:
    """Aim weights under which every class in ``classes`` is reached equally often, for
    ``crumple.target_classes`` (scaled so that the first class has 1.0).

    ``landings[k][j]`` counts the samples aimed at class k that ended in class j. Every class
    must have been aimed at. A class that misses often gets more aim, a class that misses of
    others land in gets less. Multiplicative updates keep weights positive and converge
    because each class's share grows fastest with its own weight.
    """
    matrix = landing_matrix(landings, classes)
    w = np.ones(len(classes))
    for _ in range(iterations):
        shares = (w / w.sum()) @ matrix[:, :-1]
        w *= np.sqrt(shares.mean() / np.maximum(shares, 1e-9))
        w = np.clip(w / w.max(), 1.0 / MAX_WEIGHT_RATIO, 1.0)
    return {name: float(v / w[0]) for name, v in zip(classes, w)}
