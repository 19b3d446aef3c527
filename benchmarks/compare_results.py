"""Compare two results files dataset by dataset: ``python -m benchmarks.compare_results A B``.

Used to show that a refactoring leaves a study's results unchanged: every group,
dataset (values, dtype, shape) and attribute of ``A`` must be in ``B`` and equal,
and ``B`` may not add datasets except where ``--allow-new`` says. Things that
differ between any two runs are skipped: ``/timings``, wall times
(``solve_time``, ``wall_time``), and the root attributes ``created``,
``finished``, ``git_hash``, ``codesign_version``. Floats compare exactly unless ``--rtol`` is
given. Prints one line per difference and exits 1 if there is any.

Not a benchmark (no ``bench_`` prefix): ``make bench`` does not run it. The
comparison itself (:func:`compare`) lives in ``tests/harness.py``, which the
tests import.
"""

from __future__ import annotations

import argparse
import sys

from benchmarks._harness import harness

compare = harness().compare


def main(argv: list[str] | None = None) -> int:
    """Compare two files; print the differences; 0 if equal, 1 if not."""
    parser = argparse.ArgumentParser(prog="python -m benchmarks.compare_results")
    parser.add_argument("a")
    parser.add_argument("b")
    parser.add_argument("--rtol", type=float, default=0.0)
    parser.add_argument("--ignore", default="", help="comma-separated names to skip as well")
    args = parser.parse_args(argv)
    ignore = tuple(n for n in args.ignore.split(",") if n)
    diffs = compare(args.a, args.b, rtol=args.rtol, ignore=ignore)
    for line in diffs:
        print(line)
    print(f"{len(diffs)} difference(s) between {args.a} and {args.b}")
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main())
