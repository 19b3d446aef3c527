"""One gripper for a product family: ``python -m benchmarks family [--dask]``.

On ``studies/family_parallel_jaw.toml`` (20 items: 10 ellipses and 10 rounded
boxes within ±30 % of their base sizes, one parallel-jaw gripper and one
controller, the palm's height per item) it runs the whole study — cells,
intersection, refinement and the nonlinear simulation of every refined grasp —
with the first 1, 5, 10 and 20 items (ellipses and boxes alternating, so every
subset has both kinds) on :data:`WORKERS` worker processes, and prints per run:
the wall time, the time per item, the NLP iterations of the cells and of the
refinement, the refinement's wall time, how many items the refined gripper
serves (verified, certified) and how many of those the simulation confirms.

It then fits ``t_refine ∝ n^p`` over the runs with at least 5 items (least
squares in log-log) and prints the exponent ``p`` (the issue's claim: at most
linear, ``p ≤ 1``), and the 20-item study's wall time against its 10-minute
target. With ``--dask`` the 20-item study runs once more on a local Dask cluster
of two single-threaded workers and the two refined designs are compared (they
must be identical: the same dimensions, gains and verdicts).

It asserts nothing about time (CI never runs it); it returns 1 if the 20-item
study leaves an item unserved or the Dask design differs.
"""

from __future__ import annotations

import os
import sys
import time
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np

from codesign import study as study_io
from codesign.app.compose import synthesis_spec
from codesign.objects import ExcludedSamplesWarning
from codesign.parallel import make_executor
from codesign.synthesis import run_synthesis

STUDY = Path(__file__).resolve().parents[1] / "studies" / "family_parallel_jaw.toml"
SIZES = (1, 5, 10, 20)
WORKERS = 2
TARGET = 600.0  # [s] the 20-item study on two cores


def interleaved(names: list[str]) -> list[str]:
    """The items with the two kinds alternating: ell01, box01, ell02, box02, …"""
    ell = [n for n in names if n.startswith("ell")]
    box = [n for n in names if n.startswith("box")]
    out = [n for pair in zip(ell, box, strict=False) for n in pair]
    return out + [n for n in names if n not in out]


def subset(spec, names: list[str]):
    """``spec`` with only the scenarios called ``names`` (in the study's order)."""
    keep = set(names)
    return replace(spec, scenarios=tuple(s for s in spec.scenarios if s.name in keep))


def run(spec, executor) -> tuple[float, object]:
    """The whole study on ``executor``: (wall time [s], SynthesisResult)."""
    start = time.perf_counter()
    result = run_synthesis(spec, executor=executor, on_log=lambda text: None)
    return time.perf_counter() - start, result


def served(result) -> tuple[int, int]:
    """(items the refined gripper serves certified, those the simulation confirms)."""
    cases = result.refined.scenarios if result.refined is not None else ()
    ok = [c for c in cases if c.success and c.certified]
    return len(ok), sum(c.simulation == "decays" for c in ok)


def same_design(a, b) -> bool:
    """Two refined designs are identical: dimensions, gains, margins and verdicts."""
    ra, rb = a.refined, b.refined
    if ra is None or rb is None or len(ra.scenarios) != len(rb.scenarios):
        return False
    if not np.array_equal(ra.dims, rb.dims):
        return False
    for ca, cb in zip(ra.scenarios, rb.scenarios, strict=True):
        if ca.object_name != cb.object_name or ca.success != cb.success:
            return False
        if not (np.array_equal(ca.gains, cb.gains) and np.array_equal(ca.q_g, cb.q_g)):
            return False
    return True


def main() -> int:
    """Print the scaling table (and the Dask comparison with ``--dask``)."""
    warnings.simplefilter("ignore", ExcludedSamplesWarning)
    # the nonlinear simulation of every refined grasp inside the refinement (the CLI
    # runs it as a stage of its own, on the same pool)
    spec = replace(synthesis_spec(study_io.load(STUDY)), simulate=True)
    order = interleaved([s.name for s in spec.scenarios])
    print(f"{STUDY.name}: {len(order)} items, {spec.samples} samples each, {WORKERS} workers;"
          f" load average {os.getloadavg()}")  # fmt: skip
    print(f"{'items':>5s} {'wall [s]':>9s} {'per item':>9s} {'cell it':>8s} {'refine it':>9s}"
          f" {'refine [s]':>10s} {'served':>7s} {'simulated':>9s}  method")  # fmt: skip
    rows, status, full = [], 0, None
    with make_executor(WORKERS) as pool:
        for n in SIZES:
            sub = subset(spec, order[:n])
            wall, res = run(sub, pool)
            cell_it = int(sum(np.nansum(st.iterations) for st in res.studies))
            ref = res.refined
            ok, sim = served(res)
            print(f"{n:5d} {wall:9.1f} {wall / n:9.2f} {cell_it:8d}"
                  f" {ref.iterations if ref else 0:9d} {res.timings.refine:10.1f}"
                  f" {ok:3d}/{n:<3d} {sim:5d}/{ok:<3d}  {ref.method if ref else '-'}",
                  flush=True)  # fmt: skip
            rows.append((n, wall, res.timings.refine))
            if n == SIZES[-1]:
                full = res
                if ok < n:
                    status = 1
                    print(f"     not served: {ref.message if ref else res.message}")
    big = [(n, t) for n, _, t in rows if n >= 5 and t > 0]
    if len(big) >= 2:
        p = np.polyfit(np.log([n for n, _ in big]), np.log([t for _, t in big]), 1)[0]
        print(f"refinement time ~ n^{p:.2f} over n = {[n for n, _ in big]} (claim: p <= 1)")
    print(f"20 items: {rows[-1][1]:.0f} s wall (target {TARGET:.0f} s on two cores);"
          f" load average {os.getloadavg()}")  # fmt: skip
    if "--dask" in sys.argv:
        from distributed import LocalCluster

        with LocalCluster(n_workers=WORKERS, threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster:  # fmt: skip
            with make_executor(scheduler=cluster) as dask:
                wall, res = run(subset(spec, order), dask)
        same = same_design(full, res)
        print(f"Dask, 20 items: {wall:.0f} s wall; refined design identical to the pool's: {same}")
        status = max(status, 0 if same else 1)
    return status


if __name__ == "__main__":
    raise SystemExit(main())
