"""Benchmark of codesign.parallel: serial, a 2-process pool and a 2-worker Dask cluster.

Run with ``python -m benchmarks parallel`` (or ``make bench``). The work is a
CPU-bound batch of 200 small IPOPT solves — a parametric Rosenbrock chain with
20 variables inside a ball, min Σ 100 (x_{i+1} − x_i²)² + (p − x_i)² subject to
‖x‖² ≤ 16, about 10 ms and 30–40 iterations each — whose solver is built by
``setup`` once per worker process. The same batch runs with ``workers=1``,
``workers=2`` and on a ``LocalCluster(n_workers=2, threads_per_worker=1)``; each
parallel run is timed cold (first call: worker start, imports and solver build)
and warm (second call, solvers cached). A batch of 1000 no-op units measures the
per-task overhead of each executor. Prints wall times, speed-up, parallel
efficiency T₁ / (2 T₂) and the Dask overhead over the pool; checks that every
executor returns bit-identical optima.

Then the demo study (``studies/whole_arm_ellipse.toml``): its NLP stage — the work
units of Algorithm 6.1 — on the 2-process pool and on the 2-worker LocalCluster,
side by side in one run (each executor started fresh, its start-up timed apart),
with the Dask overhead as a fraction of the pool's time; the two feasibility
matrices must be identical. ``BENCH_PARALLEL_DEMO=0`` skips this part (minutes).
Measures and checks; asserts nothing.

Import convention::

    import codesign as cds
"""

from __future__ import annotations

import logging
import os
import time
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from codesign._runtime import selftest as _selftest
from codesign.parallel import available_cores, make_executor

__all__ = ["ChainResult", "ChainSolver", "build_chain_solver", "main", "solve_chain"]

UNITS = 200
NOOP_UNITS = 1000
CHAIN_LENGTH = 20
BALL_RADIUS_SQ = 16.0  # ‖x‖² bound [-]


@dataclass(frozen=True)
class ChainSolver:
    """Per-process state: the IPOPT solver of the chain problem."""

    n: int
    solver: Any  # casadi.Function (nlpsol)


@dataclass(frozen=True)
class ChainResult:
    """One chain solve."""

    p: float
    x: np.ndarray
    f: float
    iterations: int
    success: bool
    seconds: float  # wall time of the solve inside the worker [s]


def build_chain_solver(n: int) -> ChainSolver:
    """Build the parametric chain solver (``setup``: once per worker process)."""
    x = ca.SX.sym("x", n)
    p = ca.SX.sym("p")
    objective = ca.sum1(100.0 * (x[1:] - x[:-1] ** 2) ** 2 + (p - x[:-1]) ** 2)
    solver = ca.nlpsol(
        "chain_solver",
        "ipopt",
        {"x": x, "p": p, "f": objective, "g": ca.sumsqr(x)},
        {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False},
    )
    return ChainSolver(n=n, solver=solver)


def solve_chain(state: ChainSolver, p: float) -> ChainResult:
    """Solve the chain for parameter ``p`` from x₀ = −½ (one work unit)."""
    start = time.perf_counter()
    sol = state.solver(x0=-0.5 * np.ones(state.n), p=p, lbg=-np.inf, ubg=BALL_RADIUS_SQ)
    stats = state.solver.stats()
    return ChainResult(
        p=float(p),
        x=np.asarray(sol["x"]).ravel(),
        f=float(sol["f"]),
        iterations=int(stats["iter_count"]),
        success=bool(stats["success"]),
        seconds=time.perf_counter() - start,
    )


def _timed(executor, fn, units, **kwargs):
    start = time.perf_counter()
    results = executor.map_units(fn, units, **kwargs)
    return time.perf_counter() - start, results


def _run(executor, params):
    """(cold, warm) wall times [s] of the chain batch and the no-op overhead per unit [s]."""
    kwargs = {"setup": build_chain_solver, "setup_args": (CHAIN_LENGTH,)}
    cold, results = _timed(executor, solve_chain, params, **kwargs)
    warm, again = _timed(executor, solve_chain, params, **kwargs)
    noop, _ = _timed(executor, _selftest.sleep, [0.0] * NOOP_UNITS)
    return cold, warm, noop / NOOP_UNITS, results, again


DEMO_STUDY = "studies/whole_arm_ellipse.toml"


def _demo_stage(executor, spec):
    """Wall time [s] of the demo's NLP stage on ``executor`` and its feasibility matrices."""
    from codesign.synthesis import run_synthesis

    start = time.perf_counter()
    result = run_synthesis(spec, executor=executor, on_log=lambda _text: None)
    return time.perf_counter() - start, result


def _demo(cluster_factory) -> None:
    """The demo study's NLP stage on the pool and on Dask, side by side (see the module doc)."""
    from dataclasses import replace

    import codesign as cds
    from codesign.app.compose import synthesis_spec

    spec = replace(synthesis_spec(cds.study.load(DEMO_STUDY)), refine=False)
    print(f"demo study {DEMO_STUDY}: NLP stage only (no refinement), "
          f"{spec.chunk_size} combinations per unit; load {os.getloadavg()[0]:.2f}")  # fmt: skip
    start = time.perf_counter()
    with make_executor(workers=2) as executor:
        started = time.perf_counter() - start
        pool_time, pool = _demo_stage(executor, spec)
    rows = [("pool (workers=2)", started, pool_time, pool)]
    if cluster_factory is not None:
        start = time.perf_counter()
        with cluster_factory() as cluster, make_executor(scheduler=cluster) as executor:
            started = time.perf_counter() - start
            dask_time, dask = _demo_stage(executor, spec)
        rows.append(("dask LocalCluster (2)", started, dask_time, dask))
    print(f"{'executor':<23}{'start [s]':>10}{'NLP stage [s]':>14}{'units':>7}{'identical':>10}")
    for name, started, wall, result in rows:
        identical = all(np.array_equal(a.feasible, b.feasible) and
                        np.array_equal(a.margin, b.margin, equal_nan=True)
                        for a, b in zip(result.studies, pool.studies, strict=True))  # fmt: skip
        print(f"{name:<23}{started:>10.2f}{wall:>14.2f}{result.n_solves:>7}{identical!s:>10}")
    if len(rows) == 2:
        extra = rows[1][2] - rows[0][2]
        print(f"Dask overhead on the demo's NLP stage: {extra:+.2f} s = "
              f"{extra / rows[0][2]:+.1%} of the pool's time (cluster start-up apart: "
              f"{rows[1][1]:.2f} s vs the pool's {rows[0][1]:.2f} s)")  # fmt: skip
    print(f"load average {os.getloadavg()[0]:.2f} after the demo runs")


def main() -> None:
    """Time the chain batch on every executor and print the comparison."""
    params = list(np.linspace(0.5, 1.5, UNITS))
    print(
        f"{UNITS} IPOPT solves (chain of {CHAIN_LENGTH}), {NOOP_UNITS} no-op units; "
        f"{available_cores()} cores, load average {os.getloadavg()[0]:.2f} before the run"
    )
    rows = {}
    with make_executor(workers=1) as executor:
        rows["serial (workers=1)"] = (1, *_run(executor, params))
    with make_executor(workers=2) as executor:
        rows["pool (workers=2)"] = (2, *_run(executor, params))
    try:
        from distributed import LocalCluster
    except ImportError:
        print("dask[distributed] not installed: Dask run skipped")
    else:
        dask_logger = logging.getLogger("distributed")
        level = dask_logger.level
        start = time.perf_counter()
        with LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster:
            cluster_start = time.perf_counter() - start
            with make_executor(scheduler=cluster) as executor:
                rows["dask LocalCluster (2)"] = (2, *_run(executor, params))
            # workers may log a failed heartbeat while the cluster shuts down: harmless
            dask_logger.setLevel(logging.CRITICAL)
        dask_logger.setLevel(level)
        print(f"LocalCluster start-up: {cluster_start:.2f} s (not in the times below)")

    serial_warm = rows["serial (workers=1)"][2]
    reference = rows["serial (workers=1)"][4]
    iterations = [r.iterations for r in reference]
    print(
        f"per solve: {1e3 * serial_warm / UNITS:.1f} ms serial, IPOPT iterations "
        f"{min(iterations)}–{max(iterations)} (median {int(np.median(iterations))}), "
        f"all converged: {all(r.success for r in reference)}"
    )
    print(
        "cold = first call (workers start, import, build solvers); warm = second call; "
        "in-unit = mean solve wall time inside the workers (warm); "
        "overhead = warm − Σ in-unit / workers"
    )
    print(
        f"{'executor':<23}{'cold [s]':>9}{'warm [s]':>9}{'speed-up':>9}{'effic.':>8}"
        f"{'in-unit':>11}{'overhead':>11}{'no-op/unit':>12}{'identical':>10}"
    )
    for name, (workers, cold, warm, noop, results, again) in rows.items():
        identical = all(
            np.array_equal(a.x, b.x) and a.f == b.f
            for a, b in zip(results + again, reference + reference, strict=True)
        )
        in_unit = sum(r.seconds for r in again)
        print(
            f"{name:<23}{cold:>9.2f}{warm:>9.2f}{serial_warm / warm:>9.2f}"
            f"{serial_warm / (workers * warm):>8.0%}{1e3 * in_unit / UNITS:>8.1f} ms"
            f"{warm - in_unit / workers:>9.2f} s{1e3 * noop:>9.2f} ms{identical!s:>10}"
        )
    if "dask LocalCluster (2)" in rows:
        pool, dask = rows["pool (workers=2)"], rows["dask LocalCluster (2)"]
        print(
            f"Dask overhead over the pool (warm): {dask[2] - pool[2]:+.2f} s on {UNITS} units "
            f"= {1e3 * (dask[2] - pool[2]) / UNITS:+.2f} ms/unit; "
            f"no-op task {1e3 * dask[3]:.2f} ms vs {1e3 * pool[3]:.2f} ms (pool)"
        )
    print(f"load average {os.getloadavg()[0]:.2f} after the run")
    if os.environ.get("BENCH_PARALLEL_DEMO", "1") != "0":
        try:
            from distributed import LocalCluster
        except ImportError:
            factory = None
        else:

            def factory():
                return LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                    dashboard_address=None)  # fmt: skip

        _demo(factory)


if __name__ == "__main__":
    main()
