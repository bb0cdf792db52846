"""One error type for bad dataset input, so callers can report the offending file."""

from __future__ import annotations

from pathlib import Path


class DatasetError(ValueError):
    """A dataset file is missing, unreadable or malformed.

    The message always starts with the path, so a user scanning a log of 8,000 images
    sees at once which file to fix.
    """

    def __init__(self, path: str | Path, problem: str) -> None:
        self.path = str(path)
        self.problem = problem
        super().__init__(f"{self.path}: {problem}")
