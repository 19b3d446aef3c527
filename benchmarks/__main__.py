"""Run every benchmark of the suite: ``python -m benchmarks [name ...]``.

Each ``benchmarks/bench_<name>.py`` module has a ``main()`` that measures and
prints; this runner imports them in alphabetical order (or only the names given)
so that ``make bench`` is one command. Benchmarks are never run by the tests.

``mutations`` (the mutation check of the physics tests, minutes of test runs) and
``fuzz`` (hostile studies and results files, and the read verbs' memory bound) are
not measurements of speed and run only when named: ``python -m benchmarks mutations``,
``python -m benchmarks fuzz``.
A ``main()`` that returns a non-zero int makes the runner exit with it (after the
remaining benchmarks have run). Options after the names (``python -m benchmarks
policy --reference``) are left to the benchmarks, which read them from ``sys.argv``.
"""

from __future__ import annotations

import importlib
import pkgutil
import sys
import time

import benchmarks

OPT_IN = frozenset({"fuzz", "mutations"})  # run only when named


def main(argv: list[str] | None = None) -> int:
    """Run the named benchmarks (all when none are named); return an exit code."""
    names = sorted(
        m.name.removeprefix("bench_")
        for m in pkgutil.iter_modules(benchmarks.__path__)
        if m.name.startswith("bench_")
    )
    args = list(argv if argv is not None else sys.argv[1:])
    # options (``--reference``) are the benchmarks' own: each reads them from sys.argv
    wanted = [a for a in args if not a.startswith("-")] or [n for n in names if n not in OPT_IN]
    unknown = sorted(set(wanted) - set(names))
    if unknown:
        print(f"unknown benchmark(s) {unknown}; available: {names}", file=sys.stderr)
        return 2
    status = 0
    for name in wanted:
        print(f"==== {name} " + "=" * max(0, 60 - len(name)), flush=True)
        start = time.perf_counter()
        rc = importlib.import_module(f"benchmarks.bench_{name}").main()
        if isinstance(rc, int) and rc:
            status = max(status, rc)
        print(f"---- {name}: {time.perf_counter() - start:.1f} s wall\n", flush=True)
    return status


if __name__ == "__main__":
    raise SystemExit(main())
