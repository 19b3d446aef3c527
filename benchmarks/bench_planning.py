"""Benchmark of Algorithm 6.2 online (cold plans, warm re-plans) and of its continuous mode.

Run with ``python -m benchmarks planning``. Part 1, online planning, for two
given grippers at N = 36 samples, k = 2, with pre-selection — the whole-arm paper's
whole-arm ellipse (base position free) and ``studies/plan_parallel_jaw.toml``'s
apple (every dimension fixed):

a. the cold plan (median wall time of repeats, its stages, NLP solves and the
   best combination's IPOPT iterations; target 0.1 s), and beside it the cold
   plan with ``PlanOptions(screen=True)`` (each start's geometry NLP first);
b. the warm re-plan of :class:`~codesign.planning.Replanner` after small changes
   of the pose or the load (median wall time, verification included, its CPU
   time — the wall time of an idle machine — and IPOPT iterations; target
   10 ms), side by side with the cold plan of the same changed scenario (same
   grasp? difference of ``Σ|F_i|²``), and with the ranking guard on; and where a
   warm re-plan's time goes (IPOPT, its function evaluations, the verification
   from the model, the rest), CPU time, side by side for the warm solver as it
   is and as it was before issue 14 item 3 (the NLP's iteration callback, no
   common-subexpression elimination, MUMPS's default scaling).

Part 2, on the whole-arm grasp, criterion stability, measures side by side:

1. the build time of the contact-search NLP (contacts as variables along the
   boundary) next to the ordinary co-design NLP's;
2. discrete planning with N = 12, 24, 48 samples, and continuous planning
   started from the N = 12 and N = 24 discrete searches: wall time, NLP solves
   and the least ``Σ|F_i|²`` found, so the gain of sliding the contacts can be
   read against the cost of sampling more densely;
3. the same with stability switched off, where the closed-form optimum
   ``|W|²/2`` (the weight split evenly between two vertical forces) is known.

It prints numbers and asserts nothing about time (CI never runs it).

Import convention::

    import codesign as cds
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

import codesign as cds
import gripper_topologies
from codesign.app.compose import synthesis_spec
from codesign.contact import rubber_like
from codesign.model import GraspModel
from codesign.nlp import ContactSearchNLP, GraspProblem, NLPOptions, WarmSolver, build_nlp, verify
from codesign.objects import Ellipse
from codesign.planning import Planner, PlanOptions, Replanner
from codesign.scenario import ObjectScenario
from codesign.synthesis import solvers_for

FREE = ("base_x", "base_y")
OMEGA0 = 900.0  # [rad/s], the whole-arm grasp's time scale


def _problem() -> GraspProblem:
    model = GraspModel(gripper_topologies.load("whole_arm_2r"), rubber_like(), "scalar")
    return GraspProblem(model, f_min=1.0, f_max=50.0, gain_lower=[0, -1e4, 0, -100],
                        gain_upper=[1e4, 1e4, 100, 100], friction_margin=0.8,
                        clearance=0.01)  # fmt: skip


def _scenario() -> ObjectScenario:
    return ObjectScenario.from_shape("ellipse", Ellipse(0.12, 0.08), [0.02, 0.17, 0.0],
                                     density=950.0, thickness=0.06,
                                     gravity=(0.0, -9.81))  # fmt: skip


def _row(label, nlp, scenario, dims, **options):
    planner = Planner(nlp, PlanOptions(**options))
    planner.plan(scenario, dims, free=FREE)  # warm-up (mapped functions, lazy NLPs)
    runs = [planner.plan(scenario, dims, free=FREE) for _ in range(3)]
    plan = runs[-1]
    t = float(np.median([r.timings.total for r in runs]))
    force = plan.best.total_force if plan.best else math.nan
    where = np.round(plan.best.s, 4).tolist() if plan.best else "-"
    print(f"  {label:28s} {t:8.3f} {plan.n_solves:5d} {force:14.4f}  {where}")
    return t, force


STUDY = Path(__file__).resolve().parents[1] / "studies" / "plan_parallel_jaw.toml"
ONLINE_SAMPLES = 36
REPEATS = 5
CHANGES = (  # (label, pose step [m, m, rad], wrench step [N, N, N·m]) per re-plan
    ("pose x +0.1 mm", (1e-4, 0.0, 0.0), (0.0, 0.0, 0.0)),
    ("pose x +1 mm", (1e-3, 0.0, 0.0), (0.0, 0.0, 0.0)),
    ("pose theta +0.01 rad", (0.0, 0.0, 0.01), (0.0, 0.0, 0.0)),
    ("load y -0.1 N", (0.0, 0.0, 0.0), (0.0, -0.1, 0.0)),
    ("load y -1 N", (0.0, 0.0, 0.0), (0.0, -1.0, 0.0)),
)


def _online_cases():
    """(label, nlp, scenario, dims, free) of the two given grippers."""
    problem = _problem()
    nlp = build_nlp(problem, NLPOptions(stability="criterion", omega0=OMEGA0,
                                        ipopt=(("max_iter", 100),)))  # fmt: skip
    yield (
        "whole-arm ellipse, base free",
        nlp,
        _scenario(),
        problem.model.topology.dimension_nominal,
        FREE,
    )
    study = cds.study.load(STUDY)
    spec = synthesis_spec(study)
    dims = np.array([d.nominal for d in study.gripper.dimensions])
    yield "parallel-jaw apple, all fixed", solvers_for(spec).nlp, spec.scenarios[0], dims, ()


def _eval_share(replanner) -> float:
    """CPU time [s] the last warm IPOPT call spent in the NLP's function evaluations."""
    stats = replanner.warm.solver.stats()
    names = ("nlp_f", "nlp_g", "nlp_grad_f", "nlp_jac_g", "nlp_grad")
    return float(sum(stats.get(f"t_proc_{n}", 0.0) for n in names))


def _previous_warm(nlp) -> WarmSolver:
    """The warm solver as it was before issue 14 item 3, for the side-by-side breakdown."""
    return WarmSolver(nlp, ipopt=(("mumps_scaling", 77), ("mumps_permuting_scaling", 7)),
                      casadi=(("iteration_callback", nlp.guard), ("calc_lam_p", True)),
                      cse=False)  # fmt: skip


def _median_cpu(fn, repeats: int) -> tuple:
    """(last value, median CPU time [s]) of ``repeats`` calls of ``fn``."""
    times = []
    for _ in range(repeats):
        start = time.process_time()
        out = fn()
        times.append(time.process_time() - start)
    return out, float(np.median(times))


def _breakdown(replanner, first, moved, repeats: int) -> tuple:
    """CPU times [s] of a warm re-plan: (total, IPOPT call, function evaluations,
    verification, iterations); medians of ``repeats``."""
    nlp = replanner.planner.nlp

    def once():
        replanner.state = first
        return replanner.replan(moved)

    out, total = _median_cpu(once, repeats)
    _, ipopt = _median_cpu(lambda: replanner.warm.solver(**_solver_args(first, moved, nlp)),
                           repeats)  # fmt: skip
    evals = _eval_share(replanner)
    point = out.plan.best.result.verification.point
    _, check = _median_cpu(lambda: verify(nlp.problem, nlp.options, point), repeats)
    return total, ipopt, evals, check, out.warm_iterations, out.warm


def _solver_args(first, moved, nlp) -> dict:
    """The warm IPOPT call of :meth:`Replanner.replan` for ``moved`` from ``first``."""
    res, start = first.grasp.result, first.solve.solution
    comb = moved.combination(first.grasp.geometry, first.outline, res.dn, res.slopes)
    inputs = first.solve.inputs
    return dict(x0=np.clip(start.x, inputs.lbx, inputs.ubx), p=nlp.parameters(comb),
                lbx=inputs.lbx, ubx=inputs.ubx, lbg=inputs.lbg, ubg=inputs.ubg,
                lam_x0=start.lam_x, lam_g0=start.lam_g)  # fmt: skip


def _online() -> None:
    print(f"Part 1: online planning, N = {ONLINE_SAMPLES}, k = 2, pre-selection"
          f" (load average {os.getloadavg()[0]:.2f})")  # fmt: skip
    for label, nlp, scenario, dims, free in _online_cases():
        options = PlanOptions(samples=ONLINE_SAMPLES)
        cold = Planner(nlp, options)
        cold.plan(scenario, dims, free)  # warm-up (mapped functions, caches)
        runs = [cold.plan(scenario, dims, free) for _ in range(REPEATS)]
        plan, t = runs[-1], float(np.median([r.timings.total for r in runs]))
        tm = plan.timings
        print(f"\n{label}: cold plan {t * 1e3:.1f} ms (median of {REPEATS}; sampling"
              f" {tm.sampling * 1e3:.1f}, pre-selection {tm.preselect * 1e3:.1f}, force stage"
              f" {tm.force_stage * 1e3:.1f}, reach {tm.reach * 1e3:.1f}, NLP {tm.nlp * 1e3:.1f}"
              f" ms), {plan.n_solves} NLP solves, best combination {plan.best.combination}"
              f" ({plan.best.result.iterations} IPOPT iterations)")  # fmt: skip
        screened = Planner(nlp, replace(options, screen=True))
        screened.plan(scenario, dims, free)  # warm-up (the geometry NLP, built on first use)
        alt = [screened.plan(scenario, dims, free) for _ in range(REPEATS)]
        same = alt[-1].best is not None and alt[-1].best.combination == plan.best.combination
        print(f"  with PlanOptions(screen=True): cold plan"
              f" {float(np.median([r.timings.total for r in alt])) * 1e3:.1f} ms, NLP"
              f" {alt[-1].timings.nlp * 1e3:.1f} ms, {alt[-1].n_solves} solves (screens"
              f" included), same best grasp: {same}")  # fmt: skip
        print(f"  {'change':22s} {'cold plan':>10s} {'iter':>5s}  {'warm':>9s} {'cpu':>8s}"
              f" {'iter':>5s} {'IPOPT':>8s} {'guarded':>9s}  same (re-plan/guarded)"
              f" dF [N^2]")  # fmt: skip
        replanners, profile = {}, {}
        for guard in (False, True):
            replanner = Replanner(Planner(nlp, options), guard=guard)
            replanner.plan(scenario, dims, free)
            replanners[guard] = (replanner, replanner.state)
        for name, dpose, dwrench in CHANGES:
            moved = replace(scenario, pose=scenario.pose + np.array(dpose),
                            wrench=scenario.wrench + np.array(dwrench))  # fmt: skip
            ref = [cold.plan(moved, dims, free) for _ in range(3)]
            t_cold = float(np.median([r.timings.total for r in ref]))
            rows = {}
            for guard, (replanner, first) in replanners.items():
                outs, times, cpu = [], [], []
                for _ in range(REPEATS if not guard else 3):
                    replanner.state = first  # every repeat re-plans from the same plan
                    start, start_cpu = time.perf_counter(), time.process_time()
                    outs.append(replanner.replan(moved))
                    times.append(time.perf_counter() - start)
                    cpu.append(time.process_time() - start_cpu)
                rows[guard] = (outs[-1], float(np.median(times)), _eval_share(replanner),
                               float(np.median(cpu)))  # fmt: skip
            out, t_warm, _, t_cpu = rows[False]
            best, ref_best = out.plan.best, ref[-1].best
            cold_iter = ref_best.result.iterations if ref_best is not None else -1
            line = (f"  {name:22s} {t_cold * 1e3:8.1f}ms {cold_iter:5d}  {t_warm * 1e3:7.1f}ms"
                    f" {t_cpu * 1e3:6.1f}ms")  # fmt: skip
            if best is None or ref_best is None:
                print(f"{line}  no grasp ({out.reason or 'cold plan'})")
                continue
            same = best.combination == ref_best.combination
            how = (
                ("warm" if out.warm else "cold") + "/" + ("warm" if rows[True][0].warm else "cold")
            )
            ipopt = best.result.solve_time if out.warm else math.nan
            guarded, gap = rows[True][1], best.total_force - ref_best.total_force
            print(f"{line} {out.warm_iterations:5d} {ipopt * 1e3:6.1f}ms {guarded * 1e3:7.1f}ms"
                  f"  {same!s:5s} ({how})  {gap:+.2e}")  # fmt: skip
            if out.warm and (name.endswith("0.1 mm") or name.endswith("0.1 N")):
                profile[name] = out.warm_time
        print(f"  where a warm re-plan's CPU time goes [ms] (median of {3 * REPEATS}; load"
              f" average {os.getloadavg()[0]:.2f}): now | before item 3")  # fmt: skip
        print(f"  {'change':22s} {'total':>13s} {'IPOPT':>13s} {'evaluations':>13s}"
              f" {'verification':>13s} {'rest':>13s} {'iter':>7s}")  # fmt: skip
        previous = Replanner(Planner(nlp, options))
        previous.plan(scenario, dims, free)
        previous.warm = _previous_warm(nlp)
        previous_first = previous.state  # every change re-plans from this plan
        for name in profile:
            dpose, dwrench = next((p, w) for n, p, w in CHANGES if n == name)
            moved = replace(scenario, pose=scenario.pose + np.array(dpose),
                            wrench=scenario.wrench + np.array(dwrench))  # fmt: skip
            now = _breakdown(replanners[False][0], replanners[False][1], moved, 3 * REPEATS)
            was = _breakdown(previous, previous_first, moved, 3 * REPEATS)
            cells = [(a, b) for a, b in zip(now[:4], was[:4], strict=True)]
            cells.append((now[0] - now[1] - now[3], was[0] - was[1] - was[3]))
            text = " ".join(f"{a * 1e3:6.2f}|{b * 1e3:6.2f}" for a, b in cells)
            print(f"  {name:22s} {text} {now[4]:3d}|{was[4]:3d}")
    print(f"\n(load average {os.getloadavg()[0]:.2f} after part 1)")


def main() -> None:
    """Print the measurements."""
    _online()
    print("\nPart 2: continuous mode against denser discrete sampling")
    problem, scenario = _problem(), _scenario()
    dims = problem.model.topology.dimension_nominal
    weight = scenario.mass * 9.81
    for stability in ("criterion", "none"):
        options = NLPOptions(stability=stability, omega0=OMEGA0, ipopt=(("max_iter", 100),))
        start = time.perf_counter()
        nlp = build_nlp(problem, options)
        t_nlp = time.perf_counter() - start
        start = time.perf_counter()
        ContactSearchNLP(problem, options, knots=9)
        t_cs = time.perf_counter() - start
        print(f"stability = {stability!r}: build co-design NLP {t_nlp:.3f} s, contact-search"
              f" NLP {t_cs:.3f} s (9 knots per patch)")  # fmt: skip
        if stability == "none":
            print(f"  closed-form least sum|F|^2 = |W|^2/2 = {weight**2 / 2:.4f} N^2")
        print(f"  {'search':28s} {'time [s]':>8s} {'NLP':>5s} {'sum|F|^2 [N^2]':>14s}  s")
        rows = {}
        for n in (12, 24, 48):
            rows[f"discrete {n}"] = _row(f"discrete, {n} samples", nlp, scenario, dims,
                                         samples=n)  # fmt: skip
        for n in (12, 24):
            rows[f"continuous {n}"] = _row(f"continuous from {n}, 2 starts", nlp, scenario, dims,
                                           samples=n, mode="continuous",
                                           multistart=2)  # fmt: skip
        t48, f48 = rows["discrete 48"]
        for n in (12, 24):
            t, f = rows[f"continuous {n}"]
            print(f"  continuous from {n} vs discrete 48: time x{t / t48:.2f},"
                  f" sum|F|^2 {f - f48:+.4f} N^2")  # fmt: skip


if __name__ == "__main__":
    main()
