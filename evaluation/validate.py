"""``python -m evaluation.validate DATASET``: list every problem of a dataset, exit 1 on errors.

A plain argparse tool (not Hydra): it takes one path and two flags, and is meant to be
run on a fresh download before anything else.
"""

from __future__ import annotations

import argparse
import sys
import time

from dataset_contract.validation import errors, validate_dataset


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m evaluation.validate", description=__doc__.splitlines()[0])
    parser.add_argument("dataset", help="dataset root (holds annotations.json or bg=*/annotations.json)")
    parser.add_argument("--decode", action="store_true", help="decode every image fully (slower, stricter)")
    parser.add_argument("--max-print", type=int, default=200, help="print at most this many problems")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    problems = validate_dataset(args.dataset, decode_images=args.decode)
    for problem in problems[: args.max_print]:
        print(problem)
    if len(problems) > args.max_print:
        print(f"... and {len(problems) - args.max_print} more")
    n_err = len(errors(problems))
    print(f"{args.dataset}: {n_err} error(s), {len(problems) - n_err} warning(s) "
          f"in {time.perf_counter() - start:.1f} s")
    return 1 if n_err else 0


if __name__ == "__main__":
    sys.exit(main())
