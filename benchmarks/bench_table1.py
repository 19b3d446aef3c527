"""Riedel et al.'s (2010) Table 1 (cases E–I) on the planar three-finger study.

Run with ``python -m benchmarks table1``. On ``studies/table1_three_finger.toml``
(three 2R fingers, a 150 mm square of 1 kg, 54 boundary samples, so
54·53·52 = 148,824 ordered triples) it runs, one after the other:

- E: the truly exhaustive search (:func:`codesign.planning.exhaustive_plan`) on
  :data:`WORKERS` worker processes: every triple through the force stage (on
  the workers) and the reach screen, every triple that passes both through the
  stability NLP (on the workers, each from the reach placements this process
  found), none pruned;
- F: pre-selection (the chains' reach table, then the friction cones) and the
  force bound, in this process;
- G: F stopped at the first feasible grasp;
- H, I: continuous contact positions started from the discrete search without /
  with pre-selection;
- W: the whole-arm cold plan of ``benchmarks/bench_planning.py`` (the whole-arm
  paper's ellipse, base free, N = 36, k = 2, pre-selection) from a fresh
  :class:`~codesign.planning.Planner`, beside its target.

Each case but E starts from a new :class:`~codesign.planning.Planner` (cold
reach tables; the NLP is built once, as online). For each case it prints the
wall time, the triples at each stage (enumerated, after the force stage, after
the reach screen, reaching the NLP, feasible), the NLP solves, the best grasp
and its ``Σ|F_i|²``, the time of each stage, then the ratios F/E and G/F beside
the paper's 0.068 % and 19.6 %, whether E and F select the same triple, what
bounds E's time (NLP triples × time per solve / workers) and the load average
before and after (the machine may be shared), then each target of issue 25
item 5 (E ≤ 735 s, F ≤ 1.0 s, W ≤ 0.5 s) beside the measured time, and for each
case the NLP's share (the floor no stage before the NLP can lower: the solves of
the triples that reach it, whose verdicts the search must keep). With
``--no-e`` it skips case E (minutes). It asserts nothing about time (CI never
runs it).

The floor (issue 25 item 5, measured on a shared 2-core machine at load 4–8):
E's time is its NLP's, 99 %: 5,080 triples reach the NLP and keep their
verdicts only if each gets the study's attempt policy (16,848 IPOPT solves, 3.3
per triple; 2,129 verify, 1,524 run out of iterations, 856 stall, 558 fail the
screen), about 0.5 CPU-s per triple after the deferred pin (0.62 against 0.73
on the same 40 triples), i.e. about 1,300 s of CPU per worker against the
seed's 735 s; the force stage of all 148,824 triples is 17 s, the reach 1 s. F's
floor is its 6 solves (1.2 s at load 4.5) before any pre-selection time, W's
its 13 (12 on six pairs whose links miss the clearance by 0.4 mm, which the
geometry screen rejects only near-feasibly: 3e-3 < ``confirm_below``).

Import convention::

    import codesign as cds
"""

from __future__ import annotations

import os
import sys
import time
import warnings
from collections import Counter
from dataclasses import replace
from pathlib import Path

import numpy as np

from benchmarks.bench_planning import ONLINE_SAMPLES, _online_cases
from codesign import study as study_io
from codesign.app.compose import plan_options, synthesis_spec
from codesign.objects import ExcludedSamplesWarning
from codesign.parallel import make_executor
from codesign.planning import Planner, PlanOptions, exhaustive_plan
from codesign.synthesis import build_solvers, solvers_for

STUDY = Path(__file__).resolve().parents[1] / "studies" / "table1_three_finger.toml"
SEED = {"E": 734.59, "F": 0.51, "G": 0.10, "H": 4757.0, "I": 84.50}  # [s], Table 1
TARGET = {"E": 734.59, "F": 1.0, "W": 0.5}  # [s], issue 25 item 5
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


def _row(name: str, seconds: float, plan, seed: float) -> None:
    """Print one case."""
    st = _stages(plan)
    force = plan.best.total_force if plan.best else float("nan")
    where = plan.combinations[plan.best.combination].tolist() if plan.best else "-"
    if plan.best is not None and plan.best.combination < 0:
        where = f"s = {np.round(plan.best.s, 4).tolist()}"
    print(f"{name:4s} {seconds:9.2f} {seed:9.2f} {st['enumerated']:10d}"
          f" {st['force stage']:7d} {st['reach']:6d} {st['NLP']:5d} {st['feasible']:5d}"
          f" {plan.n_solves:6d} {force:12.8f}  {where}", flush=True)  # fmt: skip
    t = plan.timings
    out = Counter(s for s in np.asarray(plan.status).tolist() if s not in NOT_NLP)
    print(f"     stages [s]: sampling {t.sampling:.2f}, pre-selection + reach table"
          f" {t.preselect:.2f}, force stage {t.force_stage:.2f}, reach {t.reach:.2f},"
          f" NLP {t.nlp:.2f}{' (summed over the workers)' if name == 'E' else ''},"
          f" continuous {t.continuous:.2f}; NLP verdicts {dict(out.most_common())}",
          flush=True)  # fmt: skip


def _whole_arm() -> tuple[float, object]:
    """The whole-arm cold plan (``bench_planning``'s first online case) from a fresh Planner."""
    _, nlp, scenario, dims, free = next(_online_cases())
    options = PlanOptions(samples=ONLINE_SAMPLES)
    Planner(nlp, options).plan(scenario, dims, free)  # warm-up: the NLP's lazy parts
    start = time.perf_counter()
    plan = Planner(nlp, options).plan(scenario, dims, free)
    return time.perf_counter() - start, plan


def _targets(times: dict, plans: dict, workers: int) -> None:
    """Each target beside its measurement, and the NLP's share of the case's time."""
    for name, target in TARGET.items():
        if name not in times:
            continue
        plan, t = plans[name], times[name]
        nlp = plan.timings.nlp / (workers if name == "E" else 1)
        per = plan.timings.nlp / max(plan.n_solves, 1)
        met = "met" if t <= target else "NOT met"
        print(f"target {name}: {t:.2f} s against <= {target:g} s: {met}; NLP {nlp:.2f} s"
              f"{' per worker' if name == 'E' else ''} = {100 * nlp / t:.0f} %"
              f" ({plan.n_solves} solves, {per * 1e3:.0f} ms each)")  # fmt: skip


def main() -> None:
    """Print the measurements."""
    warnings.simplefilter("ignore", ExcludedSamplesWarning)  # the outline's corners
    skip_e = "--no-e" in sys.argv[1:]
    load_before = os.getloadavg()
    study = study_io.load(STUDY)
    spec = synthesis_spec(study)
    start = time.perf_counter()
    solvers = solvers_for(spec)
    print(f"build NLP {time.perf_counter() - start:.2f} s; load average {load_before}")
    scenario = spec.scenarios[0]
    dims = np.array([d.nominal for d in study.gripper.dimensions])
    base = replace(plan_options(study), first_feasible=False, mode="discrete")
    cases = {
        "F": replace(base, preselect=True),
        "G": replace(base, preselect=True, first_feasible=True),
        "H": replace(base, preselect=False, mode="continuous", multistart=2),
        "I": replace(base, preselect=True, mode="continuous", multistart=2),
    }
    Planner(solvers.nlp, replace(base, samples=6)).plan(scenario, dims)  # warm-up
    print(f"{'case':4s} {'time [s]':>9s} {'seed [s]':>9s} {'enumerated':>10s} {'force':>7s}"
          f" {'reach':>6s} {'NLP':>5s} {'feas.':>5s} {'solves':>6s} {'sum|F|^2':>12s}"
          "  best triple")  # fmt: skip
    plans, times = {}, {}
    if not skip_e:
        with make_executor(WORKERS) as pool:
            start = time.perf_counter()  # includes starting the workers and their NLPs
            plans["E"] = exhaustive_plan(solvers.nlp, scenario, dims, options=base,
                                         executor=pool, setup=build_solvers,
                                         setup_args=(spec,))  # fmt: skip
            times["E"] = time.perf_counter() - start
        _row("E", times["E"], plans["E"], SEED["E"])
        print(f"     (load average after E {os.getloadavg()})")
    for name, options in cases.items():
        start = time.perf_counter()
        plans[name] = Planner(solvers.nlp, options).plan(scenario, dims)
        times[name] = time.perf_counter() - start
        _row(name, times[name], plans[name], SEED[name])
    times["W"], plans["W"] = _whole_arm()
    _row("W", times["W"], plans["W"], TARGET["W"])
    print("     (W: the whole-arm cold plan, N = 36, k = 2; its 'seed' column is the target)")
    f = plans["F"]
    print(f"G / F = {100 * times['G'] / times['F']:.1f} % (seed 19.6 %)")
    _targets(times, plans, WORKERS)
    if not skip_e:
        _exhaustive_lines(plans["E"], f, times, base)
    print(f"load average before {load_before}, after {os.getloadavg()}")


def _exhaustive_lines(e, f, times, base) -> None:
    """F / E, the same-triple check and what bounds E's time."""
    same = (e.best is not None and f.best is not None
            and np.array_equal(e.combinations[e.best.combination],
                               f.combinations[f.best.combination]))  # fmt: skip
    gap = abs(e.best.total_force - f.best.total_force) if same else float("nan")
    print(f"F / E = {100 * times['F'] / times['E']:.3f} % (published: 0.068 %); E and F select the"
          f" same triple: {same} (|Δ Σ|F|²| = {gap:.2e} N²)")  # fmt: skip
    n_nlp = _stages(e)["NLP"]
    per = e.timings.nlp / max(e.n_solves, 1)
    ties = int(np.sum(np.asarray(e.total_force) <= e.best.total_force * (1 + base.bound_tol)))
    print(f"E: {n_nlp} triples reach the NLP ({e.n_solves} solves, {per:.3f} s each in the"
          f" workers); the NLP alone takes >= {n_nlp} x {e.timings.nlp / max(n_nlp, 1):.3f} s"
          f" / {WORKERS} workers = {e.timings.nlp / WORKERS:.0f} s of E's {times['E']:.0f} s;"
          f" {ties} verified triples lie within bound_tol of the best")  # fmt: skip


if __name__ == "__main__":
    main()
