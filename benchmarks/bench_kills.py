"""Crash safety of ``codesign run``: kill the tiny study at many points, resume, compare.

``python -m benchmarks kills``. Kills runs of ``tests/data/tiny_fixture.toml``
(a ~5 s study) in two ways and resumes every killed file with ``--resume``:

- **injected**: the run is a child process whose writes are hooked (every h5py
  write, attribute, group, delete and flush call made by codesign, and the
  ``os.write``/``fsync``/``replace``/``link``/``truncate``/``unlink`` calls of
  codesign's own modules); at the n-th call it dies with ``os._exit`` — right
  after the call, or for ``os.write`` half-way through it (a torn write). The
  points are drawn from a counting run: half uniformly over all calls, half
  aimed at each writer method in turn (``append_feasibility``, ``write_map``, …);
- **signals**: real SIGKILL and SIGTERM to the main process and SIGINT to the
  process group (as a terminal's Ctrl-C), at random times of a real run, serial
  and ``--workers 2``.

Each killed file is resumed in a fresh process (``codesign run --resume
--workers 1``) and its feasibility tables and designs are compared with an
uninterrupted run's (as ``tests/test_app_run.py`` does). Prints the counts:
resumed identical / differed / refused, orphan processes (a process of the
killed run — pool worker, resource tracker — still alive 10 s after its main
process ended) and, for SIGTERM and SIGINT, clean stops (exit 128 + signal, a
one-line message, status ``interrupted``). Measures; asserts nothing.

Environment: ``CODESIGN_KILLS`` (number of kills, default 100),
``CODESIGN_KILLS_SEED`` (default 0), ``CODESIGN_KILLS_CODE`` (root of the
codesign checkout to test, default this repository: point it at another
checkout to measure that code with the same harness).

Import convention::

    import codesign as cds
"""

from __future__ import annotations

import os
import random
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

from benchmarks._harness import harness

__all__ = ["main", "plan"]

ROOT = Path(__file__).resolve().parents[1]
H = harness()
TINY, Kill, Outcome = H.TINY, H.Kill, H.Outcome
_argv, _env, judge, kill_run, run_counted = H._argv, H._env, H.judge, H.kill_run, H.run_counted


def plan(n: int, counts: dict[int, dict], seconds: float, seed: int) -> list[Kill]:
    """The kills: 60 % injected (of them 1 in 6 with 2 workers), 40 % real signals."""
    rng = random.Random(seed)
    kills = []
    n_inject = round(0.6 * n)
    n_w2 = max(1, n_inject // 6)
    for i in range(n_inject):
        workers = 2 if i < n_w2 else 1
        info = counts[workers]
        labels = info["labels"]
        if i % 2 == 0:  # uniform over all calls
            at = rng.randint(1, info["calls"])
        else:  # aimed: a writer method, then a call inside it
            kinds = sorted({lab.split("@")[1] for lab in labels})
            kind = kinds[(i // 2) % len(kinds)]
            at = 1 + rng.choice([j for j, lab in enumerate(labels) if lab.endswith("@" + kind)])
        kills.append(Kill("inject", workers, at=at, label=labels[at - 1]))
    signals = ("SIGKILL", "SIGTERM", "SIGINT")
    for i in range(n - n_inject):
        kills.append(Kill(signals[i % 3], workers=1 + (i // 3) % 2,
                          delay=rng.uniform(0.1, 1.0) * seconds))  # fmt: skip
    return kills


def main() -> None:
    """Kill ``CODESIGN_KILLS`` runs, resume each, print the counts."""
    n = int(os.environ.get("CODESIGN_KILLS", "100"))
    seed = int(os.environ.get("CODESIGN_KILLS_SEED", "0"))
    code = Path(os.environ.get("CODESIGN_KILLS_CODE", ROOT)).resolve()
    print(f"code under test: {code}; study {TINY.name}; {n} kills, seed {seed}", flush=True)
    with tempfile.TemporaryDirectory(prefix="codesign-kills-") as name:
        tmp = Path(name)
        counts = {w: run_counted(code, TINY, tmp, w) for w in (1, 2)}
        reference = tmp / "reference.h5"
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "codesign", *_argv(TINY, reference, 1)],
                       env=_env(code), check=True, cwd=tmp)  # fmt: skip
        seconds = min(time.perf_counter() - start, *(c["seconds"] for c in counts.values()))
        print(
            f"shortest uninterrupted run {seconds:.1f} s; hooked write calls: serial "
            f"{counts[1]['calls']}, --workers 2 {counts[2]['calls']}",
            flush=True,
        )
        outcomes = []
        for i, kill in enumerate(plan(n, counts, seconds, seed)):
            path = tmp / f"kill{i}.h5"
            outcome = kill_run(kill, code, TINY, path)
            outcome.resume = judge(code, TINY, path, reference)
            outcome.verdict = outcome.resume.get("verdict", "refused")
            outcomes.append(outcome)
            where = outcome.died_at or (
                f"at {outcome.signalled_at:.1f} s, ended {outcome.ended_at:.1f} s"
                if outcome.signalled_at is not None
                else f"none sent: ended at {outcome.ended_at:.1f} s"
            )
            why = (
                ""
                if outcome.verdict == "identical"
                else (f": {outcome.resume.get('stderr', '')} {outcome.resume.get('keys', '')}")
            )
            print(f"  {i:3d} {kill.kind:7s} w{kill.workers} {where:40.40s} rc {outcome.returncode}"
                  f" status {outcome.status[:24]:24s} -> {outcome.verdict}{why}"
                  f"{f'  ORPHANS {outcome.orphans}' if outcome.orphans else ''}",
                  flush=True)  # fmt: skip
            for p in tmp.glob(f"kill{i}.*"):
                p.unlink()
            for p in tmp.glob(f".kill{i}.*"):
                p.unlink()
    _summary(outcomes)


def _summary(outcomes: list[Outcome]) -> None:
    print("\nkind      workers  kills  identical  differed  refused  orphans  pipe-open"
          "  clean-stop")  # fmt: skip
    groups: dict[tuple, list[Outcome]] = {}
    for o in outcomes:
        groups.setdefault((o.kill.kind, o.kill.workers), []).append(o)
    groups[("all", 0)] = outcomes
    for (kind, workers), group in groups.items():
        verdicts = Counter(o.verdict for o in group)
        clean = (str(sum(o.clean_stop for o in group)) if kind in ("SIGTERM", "SIGINT")
                 else "-")  # fmt: skip
        print(
            f"{kind:9s} {workers or '':>7}  {len(group):5d}  {verdicts['identical']:9d}  "
            f"{verdicts['differed']:8d}  {verdicts['refused']:7d}  "
            f"{sum(o.orphans > 0 for o in group):7d}  "
            f"{sum(not o.pipe_closed for o in group):9d}  {clean:>10}"
        )


if __name__ == "__main__":
    main()
