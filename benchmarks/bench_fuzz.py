"""Fuzzing of the study loader and the results reader, and the read verbs' memory bound.

``python -m benchmarks fuzz`` (opt-in: not a measurement of speed). Three parts:

- **studies**: ``CODESIGN_FUZZ_STUDIES`` (default 2000) hostile edits of the tiny
  fixture study and of ``studies/plan_parallel_jaw.toml``
  (``tests/fuzzing.py``: :func:`mutated_study`), each checked by ``codesign check``;
- **files**: ``CODESIGN_FUZZ_FILES`` (default 400) hostile edits of a run's results
  file (:func:`mutate_results`), each read by ``show``, ``show --design design0``
  and ``export``, and every fourth also by ``simulate``, ``report`` and ``plot``;
- **runs**: the first ``CODESIGN_FUZZ_RUNS`` (default 20) generated edits of the
  tiny study that ``check`` passes are run (``codesign run --workers 1 --set
  search.samples=6``): ``check`` must have caught what ``run`` refuses, so each
  ends with exit 0 or 1 (or 2 for an output path that cannot be written);
- **memory**: a ~1 MB results file whose datasets declare 10 GB (a trace of
  671 088 640 × 2 doubles, a feasibility margin with an extra axis of 10⁸, never
  written), read by every read verb in a fresh process; the peak resident set
  (``ru_maxrss`` of the child) is printed per verb.

Counts the exit codes seen, tracebacks, exit-3 faults and malformed messages
(:attr:`fuzzing.Outcome.problems`) and prints the first few failing cases.
``CODESIGN_FUZZ_SEED`` (default 0) seeds the cases. Returns 1 if any case failed.

Import convention::

    import codesign as cds
"""

from __future__ import annotations

import collections
import json
import os
import random
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from fuzzing import mutate_results, mutated_study, outcome  # noqa: E402

TINY = ROOT / "tests" / "data" / "tiny_fixture.toml"
BASES = [TINY, ROOT / "studies" / "plan_parallel_jaw.toml"]
FAST_VERBS = [["show"], ["show", "--design", "design0"], ["export", "--csv", "{tmp}/csv"]]
SLOW_VERBS = [["simulate", "--design", "design0"], ["report", "--out", "{tmp}/r.html"],
              ["plot", "--out", "{tmp}/figures"]]  # fmt: skip
MEMORY_VERBS = [*FAST_VERBS, *SLOW_VERBS, ["map", "--design", "design0", "--axes", "s1,s2"]]


def _tally(label: str, seen: collections.Counter, failures: list, n: int, seconds: float) -> None:
    codes = ", ".join(f"exit {c}: {k}" for c, k in sorted(seen.items()))
    print(f"{label}: {n} cases in {seconds:.0f} s; {codes}; failing cases {len(failures)}")
    for case in failures[:5]:
        print("  FAIL", json.dumps(case)[:600])


def fuzz_studies(n: int, seed: int, folder: Path) -> int:
    rng = random.Random(seed)
    seen: collections.Counter = collections.Counter()
    failures = []
    start = time.perf_counter()
    texts = [b.read_text(encoding="utf-8") for b in BASES]
    for i in range(n):
        case_seed = rng.randrange(2**32)
        text = mutated_study(texts[i % len(texts)], random.Random(case_seed))
        path = folder / f"study{i % 8}.toml"
        path.write_text(text, encoding="utf-8", errors="surrogatepass")
        got = outcome(["check", str(path)])
        seen[got.code] += 1
        if got.problems:
            failures.append({"seed": case_seed, "base": i % len(texts), "problems": got.problems,
                             "err": got.err[:300]})  # fmt: skip
    _tally("studies (check)", seen, failures, n, time.perf_counter() - start)
    return len(failures)


def fuzz_runs(n: int, seed: int, folder: Path) -> int:
    rng = random.Random(seed + 2)
    seen: collections.Counter = collections.Counter()
    failures = []
    start = time.perf_counter()
    text = TINY.read_text(encoding="utf-8")
    tried = 0
    while len(seen) == 0 or sum(seen.values()) < n:
        tried += 1
        if tried > 200 * n:
            break
        case_seed = rng.randrange(2**32)
        study = mutated_study(text, random.Random(case_seed), edits=1)
        path = folder / "run_study.toml"
        path.write_text(study, encoding="utf-8", errors="surrogatepass")
        if outcome(["check", str(path)]).code != 0:
            continue
        out = folder / "run_out.h5"
        for p in (out, out.with_name(out.name + ".journal")):
            p.unlink(missing_ok=True)
        got = outcome(["run", str(path), "--workers", "1", "--quiet", "--output", str(out),
                       "--set", "search.samples=6"])  # fmt: skip
        seen[got.code] += 1
        refused = got.code == 2 and "output" not in got.err
        if got.problems or refused:
            failures.append({"seed": case_seed, "problems": got.problems or ["check passed"],
                             "err": got.err[:300]})  # fmt: skip
    _tally(f"runs of checked studies ({tried} generated)", seen, failures,
           sum(seen.values()), time.perf_counter() - start)  # fmt: skip
    return len(failures)


def _run_file(folder: Path) -> Path:
    path = folder / "tiny.h5"
    got = outcome(["run", str(TINY), "--workers", "1", "--quiet", "--output", str(path)])
    if got.code != 0:
        raise SystemExit(f"the tiny study did not run: {got.err}")
    return path


def fuzz_files(n: int, seed: int, folder: Path, good: Path) -> int:
    rng = random.Random(seed + 1)
    seen: collections.Counter = collections.Counter()
    failures = []
    start = time.perf_counter()
    n_reads = 0
    for i in range(n):
        case_seed = rng.randrange(2**32)
        case = folder / f"case{i % 4}"
        shutil.rmtree(case, ignore_errors=True)
        case.mkdir()
        path = case / "bad.h5"
        shutil.copy(good, path)
        mutate_results(path, random.Random(case_seed))
        for verb in FAST_VERBS + (SLOW_VERBS if i % 4 == 0 else []):
            got = outcome([verb[0], str(path), *(a.format(tmp=case) for a in verb[1:])])
            n_reads += 1
            seen[got.code] += 1
            if got.problems:
                failures.append({"seed": case_seed, "verb": verb[0], "problems": got.problems,
                                 "err": got.err[:300]})  # fmt: skip
    _tally(f"results files ({n_reads} reads)", seen, failures, n, time.perf_counter() - start)
    return len(failures)


_HUGE = """
import shutil, sys, h5py, numpy as np
src, dst = sys.argv[1], sys.argv[2]
shutil.copy(src, dst)
with h5py.File(dst, "r+") as f:
    sim = f["designs/design0/simulation"]
    del sim["dn"]
    sim.create_dataset("dn", shape=(671088640, 2), chunks=(65536, 2), dtype="f8")
    g = f["feasibility/ellipse"]
    shape = g["margin"].shape
    del g["margin"]
    g.create_dataset("margin", shape=(*shape, 10**8), chunks=(1, 1, 65536), dtype="f8")
    f["designs/design0"].create_dataset("padding", data=np.random.default_rng(0).random(90000))
"""

_PEAK = """
import resource, subprocess, sys
proc = subprocess.run(sys.argv[1:], capture_output=True, text=True)
peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
print(proc.returncode, peak, proc.stderr.strip().replace(chr(10), " | ")[:160])
"""


def memory(folder: Path, good: Path) -> int:
    huge = folder / "huge.h5"
    subprocess.run([sys.executable, "-c", _HUGE, str(good), str(huge)], check=True)
    declared = 671088640 * 2 * 8
    print(f"memory: {huge.stat().st_size / 1e6:.2f} MB file declaring {declared / 1e9:.1f} GB "
          "(and a margin of 10^8 per cell); peak resident set of each read verb:")  # fmt: skip
    worst = 0
    codesign = [sys.executable, "-m", "codesign"]
    for verb in MEMORY_VERBS:
        peaks = []
        for path in (huge, good):  # the hostile file, then the run's own for comparison
            work = folder / "verb"
            shutil.rmtree(work, ignore_errors=True)
            work.mkdir()
            argv = [*codesign, verb[0], str(path), *(a.format(tmp=work) for a in verb[1:])]
            done = subprocess.run([sys.executable, "-c", _PEAK, *argv], capture_output=True,
                                  text=True, check=True)  # fmt: skip
            line = done.stdout.strip().split(maxsplit=2)
            peaks.append((int(line[0]), int(line[1]), line[2] if len(line) > 2 else ""))
        (code, peak_kb, message), (good_code, good_kb, _) = peaks
        worst = max(worst, peak_kb)
        print(
            f"  {' '.join(verb[:3]):<28} hostile: exit {code} {peak_kb / 1024:5.0f} MB; "
            f"the run's file: exit {good_code} {good_kb / 1024:5.0f} MB; {message[:90]}"
        )
    print(f"memory: largest peak {worst / 1024:.0f} MB (bound 500 MB)")
    return int(worst > 500 * 1024)


def main() -> int:
    seed = int(os.environ.get("CODESIGN_FUZZ_SEED", "0"))
    n_studies = int(os.environ.get("CODESIGN_FUZZ_STUDIES", "2000"))
    n_files = int(os.environ.get("CODESIGN_FUZZ_FILES", "400"))
    n_runs = int(os.environ.get("CODESIGN_FUZZ_RUNS", "20"))
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        good = _run_file(folder)
        bad = memory(folder, good)
        bad += fuzz_studies(n_studies, seed, folder)
        bad += fuzz_files(n_files, seed, folder, good)
        bad += fuzz_runs(n_runs, seed, folder)
    print(f"fuzz: seed {seed}; {'no failing case' if not bad else f'{bad} failing cases'}")
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
