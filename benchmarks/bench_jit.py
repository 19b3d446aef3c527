"""Compiled NLP functions (``[solver] jit``) against CasADi's own evaluation, end to end.

``python -m benchmarks jit``. Runs ``codesign run`` on the demo study
(``studies/whole_arm_ellipse.toml``) as a user does — a fresh process, 2 workers —
at 16 and 48 boundary samples, with ``jit = false`` and ``jit = true``, alternately
(``CODESIGN_BENCH_REPEATS`` rounds, default 2) so that the machine's load drifts
over both alike. The compiled libraries go to a cache directory of the benchmark,
filled first (the one-time compile, timed). It prints wall times and their ratio,
and checks that both files have the same feasibility tables and design. Then the
warm re-plan of the whole-arm gripper (``benchmarks/bench_planning.py``'s case,
0.1 mm and 0.1 N steps) with and without jit: median CPU time [ms]. It asserts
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


def _replans(env: dict) -> None:
    """Warm re-plan CPU time [ms] of the whole-arm case, jit off and on."""
    from dataclasses import replace

    from benchmarks.bench_planning import FREE, OMEGA0, ONLINE_SAMPLES, _problem, _scenario
    from codesign.nlp import NLPOptions, build_nlp
    from codesign.planning import Planner, PlanOptions, Replanner

    os.environ["CODESIGN_CACHE_DIR"] = env["CODESIGN_CACHE_DIR"]
    problem, scenario = _problem(), _scenario()
    dims = problem.model.topology.dimension_nominal
    steps = {"pose x +0.1 mm": ((1e-4, 0.0, 0.0), (0.0, 0.0, 0.0)),
             "load y -0.1 N": ((0.0, 0.0, 0.0), (0.0, -0.1, 0.0))}  # fmt: skip
    for jit in (False, True):
        nlp = build_nlp(problem, NLPOptions(stability="criterion", omega0=OMEGA0, jit=jit,
                                            ipopt=(("max_iter", 100),)))  # fmt: skip
        replanner = Replanner(Planner(nlp, PlanOptions(samples=ONLINE_SAMPLES)))
        start = time.perf_counter()
        replanner.plan(scenario, dims, FREE)
        first, built = replanner.state, time.perf_counter() - start
        cells = []
        for name, (dpose, dwrench) in steps.items():
            moved = replace(scenario, pose=scenario.pose + np.array(dpose),
                            wrench=scenario.wrench + np.array(dwrench))  # fmt: skip
            times, out = [], None
            for _ in range(25):
                replanner.state = first
                t = time.process_time()
                out = replanner.replan(moved)
                times.append(time.process_time() - t)
            how = "warm" if out.warm else "cold"
            cells.append(f"{name} {1e3 * float(np.median(times)):5.2f} ms"
                         f" ({how}, {out.warm_iterations} it)")  # fmt: skip
        print(f"whole-arm warm re-plan, jit {'on ' if jit else 'off'}: {'; '.join(cells)}"
              f" (first plan {built:.1f} s; the NLP built and compiled before)")  # fmt: skip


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
        _replans(env)
        print(f"load average after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
