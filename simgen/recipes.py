"""Recipes: sequences of manipulation primitives aimed at one ViCoS configuration class.

A recipe is a list of steps; a step is one or two primitives done at the same time (a
person has two hands), planned from the towel's state when the step starts. Which corners
a recipe touches, and which variant it uses, is drawn at random, so one class is reached
along many paths. The recipes only *aim*: the class of the settled towel is measured
afterwards (:mod:`simgen.configuration`) and the sampler retries a miss.

Some recipes pass through another class on the way (a towel folded in quarters is first
folded in half): that is the recipe's *waypoint*. Once a try has reached it, a miss is
retried from there, so only the last steps are paid for again.

Wrinkles come from ``push`` and ``twist`` steps mixed into every recipe with some
probability, so that no class is a perfectly flat sheet.
"""

from __future__ import annotations

import numpy as np

from dataset_contract.configurations import CONFIGURATION_CLASSES

#: One primitive call: (name in simgen.primitives.PLANNERS, keyword arguments).
Call = tuple[str, dict]
Step = list[Call]


def _corners(rng: np.random.Generator, k: int) -> list[int]:
    return [int(c) for c in rng.permutation(4)[:k]]


def _adjacent_pairs(rng: np.random.Generator) -> tuple[int, int, int, int]:
    """Corners (a, b, c, d) with a next to b and c next to d (a -> b and c -> d along opposite edges)."""
    a = int(rng.integers(4))
    step = 1 if rng.random() < 0.5 else -1
    b = (a + step) % 4
    c = (a + 2) % 4
    d = (c + step) % 4
    return a, b, c, d


#: Depths (fraction of the diagonal) for laying two or more corners: their flaps must not meet.
_SHARED_DEPTH = (0.35, 0.5)


#: Fold-line fraction of a second fold (the first: simgen.primitives.fold's default).
SECOND_FOLD = (0.5, 0.56)


def _lay(corner: int | None, shared: bool = False) -> Call:
    return ("corner_to_cloth", dict(corner=corner, depth_range=_SHARED_DEPTH) if shared else dict(corner=corner))


def _wrinkles(rng: np.random.Generator, probability: float) -> list[Step]:
    steps: list[Step] = []
    if rng.random() < probability:
        steps.append([("push", {})] if rng.random() < 0.6 else [("twist", {})])
    return steps


def plan_recipe(rng: np.random.Generator, target: str, wrinkle_probability: float = 0.5) -> list[Step]:
    """Steps that aim the towel at configuration class ``target``."""
    if target not in CONFIGURATION_CLASSES:
        raise ValueError(f"unknown configuration class {target!r}; expected one of {CONFIGURATION_CLASSES}")
    pre = _wrinkles(rng, wrinkle_probability)
    if target == "4_table":
        return pre + _wrinkles(rng, 0.7)
    if target == "2_cloth_2_table":
        if rng.random() < 0.3:
            axis = int(rng.integers(2))
            return pre + [[("fold", dict(axis=axis, fraction_range=(0.22, 0.4)))]]
        a, b = _corners(rng, 2)
        return pre + [[_lay(a, True), _lay(b, True)]]
    if target == "2_cloth_1_table":
        a, b, c = _corners(rng, 3)
        return pre + [[("corner_under", dict(corner=c))], [_lay(a, True), _lay(b, True)]]
    if target == "2_table":
        a, b = _corners(rng, 2)
        return pre + [[("corner_under", dict(corner=a)), ("corner_under", dict(corner=b))]]
    if target == "1_table_1_cloth":
        a, b, c = _corners(rng, 3)
        return pre + [[("corner_under", dict(corner=a)), ("corner_under", dict(corner=b))], [_lay(c)]]
    if target == "3_cloth_1_table":
        if rng.random() < 0.5:  # a side folded over (2 on cloth), then one of the other two laid
            axis = int(rng.integers(2))
            return pre + [[("fold", dict(axis=axis, fraction_range=(0.3, 0.42)))], [_lay(None)]]
        a, b, c = _corners(rng, 3)
        return pre + [[_lay(a, True), _lay(b, True)], [_lay(c, True)]]
    if target == "1_cloth_1_table_crumpled":
        a, b, c = _corners(rng, 3)
        side = int(rng.integers(2))
        return [[("corner_under", dict(corner=a)), ("corner_under", dict(corner=b))], [_lay(c)],
                [("push", dict(side=side)), ("push", dict(side=side + 2))]]
    if target == "2_cloth":
        a, b, c, d = _adjacent_pairs(rng)
        return pre + [[("corner_under", dict(corner=b)), ("corner_under", dict(corner=d))],
                      [_lay(a, True), _lay(c, True)]]
    axis = int(rng.integers(2))
    steps = [[("fold", dict(axis=axis))]]   # folded from a spread towel; wrinkles would spoil the stack
    if target == "fold_2x":  # the folded stack is thicker and stiffer: it needs less overshoot
        steps.append([("fold", dict(axis=1 - axis, fraction_range=SECOND_FOLD))])
    return steps


#: target -> (steps done, the class they reach): see the module doc.
WAYPOINTS: dict[str, tuple[int, str]] = {
    "fold_2x": (1, "fold_1x"),                   # folded in half, the second fold still to do
    # not the crumpled class: its tucks decide the footprint, so a miss needs new tucks, and
    # pushes retried on a kept 1_table_1_cloth state reached it in 1 of 12 configurations
    # against 3 of 12 re-planned from the start
}


def recipe_waypoint(target: str) -> tuple[int, str] | None:
    """(steps, class) when the recipe for ``target`` passes through ``class`` after ``steps`` steps."""
    return WAYPOINTS.get(target)
