"""Splits are data (conf/split/*.yaml), not code: a union of tag rules.

A rule maps tag names to allowed values; a sample matches a rule when every named tag
has an allowed value, and belongs to the split when it matches any rule. No rules means
every sample. ``exclude`` rules remove samples afterwards.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field

from dataset_contract.reader import Sample


@dataclass(frozen=True)
class Split:
    name: str
    include: Sequence[Mapping[str, Sequence[str]]] = field(default_factory=tuple)
    exclude: Sequence[Mapping[str, Sequence[str]]] = field(default_factory=tuple)

    def contains(self, sample: Sample) -> bool:
        def matches(rule: Mapping[str, Sequence[str]]) -> bool:
            return all(str(sample.tags.get(tag)) in {str(v) for v in allowed} for tag, allowed in rule.items())

        included = not self.include or any(matches(r) for r in self.include)
        return included and not any(matches(r) for r in self.exclude)


def filter_samples(samples: Iterable[Sample], split: Split | None) -> list[Sample]:
    """The samples that belong to ``split`` (all of them when split is None)."""
    return [s for s in samples if split is None or split.contains(s)]
