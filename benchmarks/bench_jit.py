"""Compiled NLP functions (``[solver] jit``) against CasADi's own evaluation, end to end.

``python -m benchmarks jit``. Runs ``codesign run`` on the demo study
(``studies/whole_arm_ellipse.toml``) as a user does — a fresh process, 2 workers —
at 16 and 48 boundary samples, with ``jit = false`` and ``jit = true``, alternately
(``CODESIGN_BENCH_REPEATS`` rounds, default 2) so that the machine's load drifts
over both alike. The compiled libraries go to a cache directory of the benchmark,
filled first (the one-time compile, timed). It prints wall times and their ratio,
and checks that both files have the same feasibility tables and design. It asserts
nothing about time (CI never runs it).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from codesign import results

ROOT = Path(__file__).resolve().parents[1]
DEMO = ROOT / "studies" / "whole_arm_ellipse.toml"


def _study(folder: Path, samples: int, jit: bool) -> Path:
    text = DEMO.read_text().replace("samples = 16", f"samples = {samples}", 1)
    text = text.replace("[solver]\n", f"[solver]\njit = {'true' if jit else 'false'}\n", 1)
    path = folder / f"s{samples}_{'jit' if jit else 'plain'}.toml"
    path.write_text(text.replace('path = "results/whole_arm_ellipse.h5"',
                                 f'path = "{folder / path.stem}.h5"', 1))  # fmt: skip
    return path


def _run(path: Path, env: dict) -> float:
    out = path.with_suffix(".h5")
    out.unlink(missing_ok=True)
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "codesign", "run", str(path), "--workers", "2",
                    "--out", str(out)], check=True, env=env, capture_output=True)  # fmt: skip
    return time.perf_counter() - start


def _tables(path: Path):
    with results.open(path.with_suffix(".h5"), warn=False) as f:
        t = f.feasibility.tables[next(iter(f.feasibility.tables))]
        design = f.designs[next(iter(f.designs))] if f.designs else None
        return (np.asarray(t.feasible), np.asarray(t.iterations),
                None if design is None else np.asarray(design.dims))  # fmt: skip


def main() -> None:
    """Print the comparison."""
    repeats = int(os.environ.get("CODESIGN_BENCH_REPEATS", "2"))
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        env = {**os.environ, "CODESIGN_CACHE_DIR": str(folder / "cache")}
        print(f"load average before: {os.getloadavg()}")
        start = time.perf_counter()
        _run(_study(folder, 5, True), env)  # fills the cache: the one-time compile
        print(f"first run with jit (compiles the co-design NLP and its screen):"
              f" {time.perf_counter() - start:.1f} s")  # fmt: skip
        for samples in (16, 48):
            paths = {jit: _study(folder, samples, jit) for jit in (False, True)}
            times = {False: [], True: []}
            for _ in range(repeats):
                for jit in (False, True):
                    times[jit].append(_run(paths[jit], env))
            plain, fast = _tables(paths[False]), _tables(paths[True])
            same = all(np.array_equal(a, b) for a, b in zip(plain[:2], fast[:2], strict=True))
            same_design = plain[2] is not None and np.array_equal(plain[2], fast[2])
            t0, t1 = min(times[False]), min(times[True])
            print(f"{samples} samples, 2 workers: jit off {t0:6.1f} s, on {t1:6.1f} s"
                  f" (best of {repeats}), x{t0 / t1:.2f}; same tables {same},"
                  f" same design {same_design}")  # fmt: skip
        print(f"load average after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
