"""The ten corner configurations of the ViCoS Towel Dataset, as a label every package shares.

ViCoS photographed each towel in ten corner configurations, equally often (the paper's
Table III has one row per configuration). simgen labels each synthetic sample with the
same classes, from counts of the towel's *uncovered* corners: those lying on the table,
those lying on the towel itself ("on cloth"), and whether the towel was folded. The
counts come from the 3-D state, not from one camera, so clutter that happens to cover a
corner in one view does not change what configuration the towel is in (ViCoS shot each
configuration with and without clutter, under the same label).

Class names are short slugs (they end up in file tags and table rows); ``DESCRIPTIONS``
has the paper's wording.
"""

from __future__ import annotations

from collections.abc import Mapping

#: The ten ViCoS configurations, in the order of the paper's Table III.
CONFIGURATION_CLASSES = (
    "4_table",
    "2_cloth_2_table",
    "2_cloth_1_table",
    "2_table",
    "1_table_1_cloth",
    "3_cloth_1_table",
    "1_cloth_1_table_crumpled",
    "2_cloth",
    "fold_1x",
    "fold_2x",
)
#: A state that is none of the ten (for example 3 on table, or nothing visible).
OTHER = "other"

DESCRIPTIONS = {
    "4_table": "4 on table",
    "2_cloth_2_table": "2 on cloth, 2 on table",
    "2_cloth_1_table": "2 on cloth, 1 on table",
    "2_table": "2 on table",
    "1_table_1_cloth": "1 on table, 1 on cloth",
    "3_cloth_1_table": "3 on cloth, 1 on table",
    "1_cloth_1_table_crumpled": "1 on cloth, 1 on table (more crumpled)",
    "2_cloth": "2 on cloth",
    "fold_1x": "1x folded (2 visible)",
    "fold_2x": "2x folded (1 visible)",
    OTHER: "none of the ten",
}

#: (on_table, on_cloth) uncovered corners of each class that is defined by counts alone.
CORNER_COUNTS = {
    "4_table": (4, 0),
    "2_cloth_2_table": (2, 2),
    "2_cloth_1_table": (1, 2),
    "2_table": (2, 0),
    "1_table_1_cloth": (1, 1),
    "3_cloth_1_table": (1, 3),
    "1_cloth_1_table_crumpled": (1, 1),
    "2_cloth": (0, 2),
}
#: Uncovered corners of the folded classes (on table or on cloth, in any mix).
FOLDED_VISIBLE = {"fold_1x": 2, "fold_2x": 1}

#: ViCoS captured every configuration equally often.
VICOS_PROPORTIONS: dict[str, float] = {name: 1.0 / len(CONFIGURATION_CLASSES) for name in CONFIGURATION_CLASSES}
#: Mean visible corners per ViCoS image implied by the ten classes (4+4+3+2+2+4+2+2+2+1)/10.
VICOS_MEAN_VISIBLE_CORNERS = 2.6


def classify_configuration(on_table: int, on_cloth: int, folds: int, crumpled: bool) -> str:
    """The configuration class of a towel state.

    ``on_table`` and ``on_cloth`` count uncovered corners by what they lie on; ``folds``
    is how many fold-in-half operations were applied (each halves the towel along an
    axis); ``crumpled`` separates the two "1 on table, 1 on cloth" classes. A folded
    towel with the visible count of a folded class is that class; otherwise the counts
    decide (a fold short of half, say, leaves 2 on cloth and 2 on table).
    """
    if min(on_table, on_cloth, folds) < 0:
        raise ValueError(f"corner and fold counts must be >= 0, got {on_table}, {on_cloth}, {folds}")
    visible = on_table + on_cloth
    if folds >= 2 and visible == FOLDED_VISIBLE["fold_2x"]:
        return "fold_2x"
    if folds >= 1 and visible == FOLDED_VISIBLE["fold_1x"]:
        return "fold_1x"
    if (on_table, on_cloth) == (1, 1):
        return "1_cloth_1_table_crumpled" if crumpled else "1_table_1_cloth"
    for name, counts in CORNER_COUNTS.items():
        if counts == (on_table, on_cloth):
            return name
    return OTHER


def check_class_weights(weights: Mapping[str, float], key: str) -> dict[str, float]:
    """Normalised target weights over the ten classes; names the config key on a bad entry."""
    out: dict[str, float] = {}
    for name, w in weights.items():
        if name not in CONFIGURATION_CLASSES:
            raise ValueError(f"config key '{key}.{name}' is not a configuration class; expected one of "
                             f"{', '.join(CONFIGURATION_CLASSES)}")
        if float(w) < 0:
            raise ValueError(f"config key '{key}.{name}' must be >= 0, got {w}")
        out[name] = float(w)
    total = sum(out.values())
    if total <= 0:
        raise ValueError(f"config key '{key}' needs at least one positive weight")
    return {name: w / total for name, w in out.items()}
