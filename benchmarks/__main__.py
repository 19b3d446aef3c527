"""Run every benchmark of the suite: ``python -m benchmarks [name ...]``.

Each ``benchmarks/bench_<name>.py`` module has a ``main()`` that measures and
prints; this runner imports them in alphabetical order (or only the names given)
so that ``make bench`` is one command. A ``main()`` that checks something (e.g.
``certificates``: no false certificate) returns a non-zero int on failure; the
runner still runs the others and then exits with 1. Benchmarks are never run by
the tests.
"""

from __future__ import annotations

import importlib
import pkgutil
import sys
import time

import benchmarks


def main(argv: list[str] | None = None) -> int:
    """Run the named benchmarks (all when none are named); return an exit code."""
    names = sorted(
        m.name.removeprefix("bench_")
        for m in pkgutil.iter_modules(benchmarks.__path__)
        if m.name.startswith("bench_")
    )
    wanted = list(argv if argv is not None else sys.argv[1:]) or names
    unknown = sorted(set(wanted) - set(names))
    if unknown:
        print(f"unknown benchmark(s) {unknown}; available: {names}", file=sys.stderr)
        return 2
    failed = []
    for name in wanted:
        print(f"==== {name} " + "=" * max(0, 60 - len(name)), flush=True)
        start = time.perf_counter()
        status = importlib.import_module(f"benchmarks.bench_{name}").main()
        print(f"---- {name}: {time.perf_counter() - start:.1f} s wall\n", flush=True)
        if status:
            failed.append(name)
    if failed:
        print(f"failed check(s) in benchmark(s) {failed}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
