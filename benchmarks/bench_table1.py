"""Seed 003's Table 1 (cases E–I) on the planar three-finger study.

Run with ``python -m benchmarks table1``. On ``studies/table1_three_finger.toml``
(three 2R fingers, a 150 mm square of 1 kg, 54 boundary samples, so
54·53·52 = 148,824 ordered triples) it runs, one after the other in one process:

- E: no pre-selection — every triple through the force stage and the reach
  screen, the NLP in ascending force-bound order until the bound reaches the best
  verified grasp (the exhaustive search's answer: the bound is a lower bound of
  the NLP's objective). The truly exhaustive search
  (:func:`codesign.planning.exhaustive_plan`, every triple that passes the force
  stage and the reach screen solved) is not run at 54 samples: the benchmark
  prints how many triples would reach the NLP and the time that bounds it
  (per-NLP time × count / workers);
- F: pre-selection (the chains' reach table, then the friction cones) and the bound;
- G: F stopped at the first feasible grasp;
- H, I: continuous contact positions started from the discrete search without /
  with pre-selection.

For each case it prints the wall time, the triples at each stage (enumerated,
after the force stage, after the reach screen, reaching the NLP, feasible), the
best grasp and its ``Σ|F_i|²``, and the ratios F/E and G/F beside the seed's
0.068 % and 19.6 %. It asserts nothing about time (CI never runs it).

Import convention::

    import codesign as cds
"""

from __future__ import annotations

import os
import time
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np

from codesign import study as study_io
from codesign.app.compose import plan_options, synthesis_spec
from codesign.objects import ExcludedSamplesWarning
from codesign.planning import Planner
from codesign.synthesis import solvers_for

STUDY = Path(__file__).resolve().parents[1] / "studies" / "table1_three_finger.toml"
SEED = {"E": 734.59, "F": 0.51, "G": 0.10, "H": 4757.0, "I": 84.50}  # [s], Table 1
WORKERS = 2
NOT_NLP = {"Preselect_Rejected", "Force_Infeasible", "Unreachable", "Collision",
           "Pruned_By_Bound", "Not_Evaluated"}  # fmt: skip


def _stages(plan) -> dict[str, int]:
    """Triples at each stage of one plan."""
    status = np.asarray(plan.status)
    forced = np.isfinite(np.asarray(plan.force_bound))
    reached = forced & ~np.isin(status, ["Unreachable", "Collision"])
    return {
        "enumerated": len(status),
        "force stage": int(forced.sum()),
        "reach": int(reached.sum()),
        "NLP": int(np.sum(~np.isin(status, list(NOT_NLP)))),
        "feasible": int(np.sum(np.isfinite(np.asarray(plan.total_force)))),
    }


def main() -> None:
    """Print the measurements."""
    warnings.simplefilter("ignore", ExcludedSamplesWarning)  # the outline's corners
    study = study_io.load(STUDY)
    spec = synthesis_spec(study)
    start = time.perf_counter()
    solvers = solvers_for(spec)
    print(f"build NLP {time.perf_counter() - start:.2f} s; load average {os.getloadavg()}")
    scenario = spec.scenarios[0]
    dims = np.array([d.nominal for d in study.gripper.dimensions])
    base = replace(plan_options(study), first_feasible=False, mode="discrete")
    cases = {
        "E": replace(base, preselect=False),
        "F": replace(base, preselect=True),
        "G": replace(base, preselect=True, first_feasible=True),
        "H": replace(base, preselect=False, mode="continuous", multistart=2),
        "I": replace(base, preselect=True, mode="continuous", multistart=2),
    }
    Planner(solvers.nlp, replace(base, samples=6)).plan(scenario, dims)  # warm-up
    head = (
        f"{'case':4s} {'time [s]':>9s} {'seed [s]':>9s} {'enumerated':>10s} {'force':>7s}"
        f" {'reach':>6s} {'NLP':>4s} {'feas.':>5s} {'solves':>6s} {'sum|F|^2':>9s}  best s"
    )
    print(head)
    plans, times = {}, {}
    for name, options in cases.items():
        start = time.perf_counter()
        plan = Planner(solvers.nlp, options).plan(scenario, dims)
        times[name], plans[name] = time.perf_counter() - start, plan
        st = _stages(plan)
        force = plan.best.total_force if plan.best else float("nan")
        where = np.round(plan.best.s, 4).tolist() if plan.best else "-"
        print(f"{name:4s} {times[name]:9.2f} {SEED[name]:9.2f} {st['enumerated']:10d}"
              f" {st['force stage']:7d} {st['reach']:6d} {st['NLP']:4d} {st['feasible']:5d}"
              f" {plan.n_solves:6d} {force:9.4f}  {where}", flush=True)  # fmt: skip
        t = plan.timings
        print(f"     stages [s]: sampling {t.sampling:.2f}, pre-selection + reach table"
              f" {t.preselect:.2f}, force stage {t.force_stage:.2f}, reach {t.reach:.2f},"
              f" NLP {t.nlp:.2f}, continuous {t.continuous:.2f}", flush=True)  # fmt: skip
    e, f = plans["E"], plans["F"]
    same = (e.best is not None and f.best is not None
            and np.array_equal(e.combinations[e.best.combination],
                               f.combinations[f.best.combination]))  # fmt: skip
    print(f"F / E = {100 * times['F'] / times['E']:.3f} % (seed 0.068 %), same best grasp: {same}")
    print(f"G / F = {100 * times['G'] / times['F']:.1f} % (seed 19.6 %)")
    n_exhaustive = _stages(e)["reach"]
    solves = sum(p.n_solves for p in plans.values() if p.mode == "discrete")
    per_nlp = sum(p.timings.nlp for p in plans.values() if p.mode == "discrete") / max(solves, 1)
    bound = n_exhaustive * per_nlp / WORKERS
    print(f"truly exhaustive E: {n_exhaustive} triples pass the force stage and the reach screen"
          f" and would each need an NLP solve; at {per_nlp:.2f} s per solve (mean of the"
          f" discrete cases) on {WORKERS} workers that is >= {bound:.0f} s, on top of E's"
          f" cheap stages ({e.timings.sampling + e.timings.preselect + e.timings.force_stage:.1f}"
          f" s, the force stage of all {len(e.combinations)} triples"
          f" {e.timings.force_stage:.1f} s)")  # fmt: skip
    print(f"load average after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
