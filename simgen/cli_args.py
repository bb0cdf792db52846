"""Let Hydra entry points take a dataset folder as a plain first argument.

``python -m simgen.card DATASET compare=OTHER`` reads better than ``dataset=DATASET``;
this rewrites that first bare argument into the override before Hydra parses argv.
"""

from __future__ import annotations

import sys


def positional_to_override(key: str, argv: list[str] | None = None) -> None:
    """Rewrite ``argv[1]`` (default: ``sys.argv``) to ``key=<value>`` when it is a bare word:
    no ``=`` and no leading ``-``, so Hydra's own flags (``-m``, ``--cfg``, ``--help``) and
    ordinary overrides pass through unchanged."""
    args = sys.argv if argv is None else argv
    if len(args) > 1 and "=" not in args[1] and not args[1].startswith("-"):
        args[1] = f"{key}={args[1]}"
