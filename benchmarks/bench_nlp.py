"""Benchmark of the co-design NLP, Algorithm 6.1's solves and Algorithm 6.2's latency.

Run with ``python -m benchmarks nlp`` (or ``make bench``). On the whole-arm paper's whole-arm
grasp (whole_arm_2r, n = 5; the 120 × 80 mm rubber-like ellipse) it measures, in
one run:

1. the build time of the grasp model and of the co-design NLP;
2. the median IPOPT time per (combination, cell) of a small Algorithm 6.1 study
   (12 boundary samples, 3 cells on link 1): *cold* (the first cell a combination
   is solved in) and *warm* (later cells, which start from the previous cell's
   gains and slopes);
3. the same NLPs (same variables, bounds, objective and constraints, same start)
   solved by a naive baseline — scipy's SLSQP on numeric CasADi evaluations of
   the objective and the constraints, derivatives by finite differences — and
   the speed-up of IPOPT with CasADi's exact first derivatives;
4. Algorithm 6.2's latency for 36 samples and k = 2 with and without
   pre-selection, staged and with free forces, first-feasible and continuous, as
   a table in the manner of Riedel et al.'s (2010) Table 1.

It prints numbers and asserts nothing about time (CI never runs it).

Import convention::

    import codesign as cds
"""

from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np
from scipy.optimize import minimize

import gripper_topologies
from codesign.contact import rubber_like
from codesign.model import GraspModel
from codesign.nlp import GraspProblem, NLPOptions, SolvePolicy, build_nlp
from codesign.objects import Ellipse
from codesign.planning import Planner, PlanOptions
from codesign.scenario import (
    ObjectScenario,
    ReachTask,
    pad_radii,
    penetration_bounds,
    reach_solver,
    world_contacts,
)
from codesign.synthesis import SynthesisSpec, run_synthesis, solvers_for

__all__ = ["main"]

GAINS = ((0.0, -1e4, 0.0, -100.0), (1e4, 1e4, 100.0, 100.0))
OMEGA0 = 900.0  # [rad/s], the whole-arm grasp's stiffness time scale (demo)


def _scenario() -> ObjectScenario:
    return ObjectScenario.from_shape(
        "ellipse",
        Ellipse(0.12, 0.08),
        (0.02, 0.17, 0.0),
        density=950.0,
        thickness=0.06,
        gravity=(0.0, -9.81),
    )


def _spec(topo, law) -> SynthesisSpec:
    cells = [1] * topo.n_dims
    cells[topo.dimension_index("link1_length")] = 3
    return SynthesisSpec(
        topo,
        law,
        (_scenario(),),
        f_min=1.0,
        f_max=50.0,
        gain_lower=GAINS[0],
        gain_upper=GAINS[1],
        friction_margin=0.8,
        clearance=0.01,
        options=NLPOptions(stability="criterion", omega0=OMEGA0, ipopt=(("max_iter", 150),)),
        cells=tuple(cells),
        samples=12,
        policy=SolvePolicy(max_iter=(150,)),
        refine=False,
    )


def _build_times(topo, law) -> tuple[GraspProblem, float, float]:
    start = time.perf_counter()
    model = GraspModel(topo, law, "scalar")
    t_model = time.perf_counter() - start
    problem = GraspProblem(
        model,
        f_min=1.0,
        f_max=50.0,
        gain_lower=GAINS[0],
        gain_upper=GAINS[1],
        friction_margin=0.8,
        clearance=0.01,
    )
    start = time.perf_counter()
    nlp = build_nlp(problem, NLPOptions(stability="criterion", omega0=OMEGA0))
    t_nlp = time.perf_counter() - start
    print(
        f"grasp model built in {t_model:.3f} s; co-design NLP ({nlp.n_x} variables,"
        f" {len(nlp.g_names)} constraints, {nlp.n_p} parameters) built in {t_nlp:.3f} s"
    )
    return problem, t_model, t_nlp


def _study_solves(spec) -> tuple:
    result = run_synthesis(spec)
    st = result.studies[0]
    solved = st.iterations > 0
    earlier = np.cumsum(st.feasible, axis=1) - st.feasible  # feasible cells before this one
    cold, warm = solved & (earlier == 0), solved & (earlier > 0)
    print(
        f"Algorithm 6.1, {spec.samples} samples x {spec.n_cells} cells: {int(solved.sum())}"
        f" NLP solves in {result.timings.nlp:.2f} s (incl. reach searches);"
        f" {int(st.feasible.sum())} feasible"
    )
    for name, mask in (("cold", cold), ("warm", warm)):
        if not mask.any():
            print(f"  {name}: none")
            continue
        ok = mask & st.feasible
        print(
            f"  {name}: median {np.median(st.solve_time[mask]) * 1e3:.1f} ms over"
            f" {int(mask.sum())} solves (successes: median"
            f" {np.median(st.solve_time[ok]) * 1e3 if ok.any() else math.nan:.1f} ms,"
            f" {np.median(st.iterations[ok]) if ok.any() else math.nan:.0f} iterations,"
            f" {int(ok.sum())})"
        )
    return result


def _slsqp(nlp, data, max_iter=200):
    """The NLP by SLSQP: numeric f and g from CasADi, derivatives by finite differences."""
    oracle = nlp.solver.oracle()
    p = data.p
    f = lambda x: float(oracle(x, p)[0])  # noqa: E731
    g = lambda x: np.asarray(oracle(x, p)[1]).ravel()  # noqa: E731
    lbg, ubg = data.lbg, data.ubg
    eq = np.flatnonzero(lbg == ubg)
    lo = np.flatnonzero((lbg != ubg) & np.isfinite(lbg))
    hi = np.flatnonzero((lbg != ubg) & np.isfinite(ubg))
    cons = [
        {"type": "eq", "fun": lambda x: g(x)[eq] - lbg[eq]},
        {"type": "ineq", "fun": lambda x: np.concatenate([g(x)[lo] - lbg[lo], ubg[hi] - g(x)[hi]])},
    ]
    bounds = [
        (None if not math.isfinite(a) else a, None if not math.isfinite(b) else b)
        for a, b in zip(data.lbx, data.ubx, strict=True)
    ]
    x0 = np.clip(data.x0, data.lbx, data.ubx)
    start = time.perf_counter()
    sol = minimize(
        f,
        x0,
        method="SLSQP",
        bounds=bounds,
        constraints=cons,
        options={"maxiter": max_iter, "ftol": 1e-10},
    )
    elapsed = time.perf_counter() - start
    viol = np.max(
        np.concatenate([[0.0], np.maximum(lbg - g(sol.x), 0), np.maximum(g(sol.x) - ubg, 0)])
    )
    return elapsed, bool(sol.success and viol < 1e-6), int(sol.nit), viol


def _baseline(spec, result, count=4) -> None:
    nlp = solvers_for(spec).nlp
    reach = reach_solver(nlp)
    st = result.studies[0]
    lower, upper = spec.cell_bounds()
    rows = [(j, c) for c in range(spec.n_cells) for j in np.flatnonzero(st.feasible[:, c])]
    rows = rows[:: max(1, len(rows) // count)][:count]
    times = {"cold": ([], [], [0, 0]), "warm": ([], [], [0, 0])}
    per_it = ([], [])  # time per iteration [s]: IPOPT, SLSQP
    for j, c in rows:
        comb = st.combination(spec, j)
        lo, hi = lower[c], upper[c]
        pts, nrm, outline = world_contacts(comb)
        dn_lo, dn_hi = penetration_bounds(
            nlp.problem, 1 / comb.geometry.curvature, pad_radii(nlp.problem.model)
        )
        place = reach.search(
            ReachTask(pts, nrm, lo, hi, 0.5 * (lo + hi), comb.dn, dn_lo, dn_hi, outline)
        )
        cold = (replace(comb, dn=place.dn[0]), {"dims0": place.dims[0], "q_g0": place.q_g[0]})
        res = nlp.solve(cold[0], lo, hi, **cold[1])
        # warm: the same NLP from IPOPT's solution (slacks re-initialised from it)
        warm = (
            replace(comb, dn=res.dn, slopes=res.slopes),
            {"dims0": res.dims, "q_g0": res.q_g, "gains0": res.gains},
        )
        line = f"  combination {j:3d} cell {c}:"
        for name, (cmb, start) in (("cold", cold), ("warm", warm)):
            data = nlp.solver_inputs(cmb, lo, hi, **start)
            r = nlp.solve(cmb, lo, hi, **start)
            elapsed, ok, nit, viol = _slsqp(nlp, data)
            t_ip, t_sq, n_ok = times[name]
            t_ip.append(r.solve_time)
            t_sq.append(elapsed)
            n_ok[0] += r.success
            n_ok[1] += ok
            per_it[0].append(r.solve_time / max(r.iterations, 1))
            per_it[1].append(elapsed / max(nit, 1))
            line += (
                f" {name}: IPOPT {r.solve_time * 1e3:6.1f} ms ({r.iterations:3d} it,"
                f" {'ok' if r.success else 'failed'}), SLSQP+FD {elapsed * 1e3:7.1f} ms"
                f" ({nit:3d} it, {'ok' if ok else f'failed, violation {viol:.0e}'});"
            )
        print(line)
    for name, (t_ip, t_sq, (ok_ip, ok_sq)) in times.items():
        print(
            f"  {name}: median IPOPT {np.median(t_ip) * 1e3:.1f} ms ({ok_ip}/{len(rows)}"
            f" verified) vs SLSQP with finite differences {np.median(t_sq) * 1e3:.1f} ms"
            f" ({ok_sq}/{len(rows)} converged): {np.median(t_sq) / np.median(t_ip):.0f}x"
            " (target >= 20x)"
        )
    ratio = np.median(per_it[1]) / np.median(per_it[0])
    print(
        f"  per iteration: IPOPT {np.median(per_it[0]) * 1e3:.2f} ms, SLSQP+FD"
        f" {np.median(per_it[1]) * 1e3:.2f} ms ({ratio:.0f}x); a failed SLSQP run stops at"
        " its iteration limit, so its ratio above is a lower bound"
    )


def _planning(problem) -> None:
    nlp = build_nlp(
        problem, NLPOptions(stability="criterion", omega0=OMEGA0, ipopt=(("max_iter", 100),))
    )
    scenario, dims = _scenario(), problem.model.topology.dimension_nominal
    print(
        "Algorithm 6.2, 36 samples, k = 2 (1260 ordered pairs), base position free;"
        " median of 3 runs after a warm-up:"
    )
    print(
        f"  {'mode':10s} {'forces':6s} {'presel.':7s} {'first':5s} {'time [s]':>9s}"
        f" {'NLP':>4s} {'reach':>5s} {'sum|F|^2 [N^2]':>15s}  grasp (samples)"
    )
    table = [
        ("discrete", True, False, False),
        ("discrete", True, True, False),
        ("discrete", True, True, True),
        ("discrete", False, False, False),
        ("discrete", False, True, False),
        ("discrete", False, True, True),
        ("continuous", False, True, False),
    ]
    for mode, staged, pre, first in table:
        planner = Planner(
            nlp,
            PlanOptions(
                samples=36,
                mode=mode,
                staged=staged,
                preselect=pre,
                first_feasible=first,
                multistart=2,
            ),
        )
        planner.plan(scenario, dims, free=("base_x", "base_y"))  # warm-up (mapped functions)
        runs = [planner.plan(scenario, dims, free=("base_x", "base_y")) for _ in range(3)]
        plan = runs[-1]
        t = np.median([r.timings.total for r in runs])
        force = plan.best.total_force if plan.best else math.nan
        where = (
            plan.combinations[plan.best.combination].tolist()
            if plan.best and plan.best.combination >= 0
            else np.round(plan.best.s * 36, 2).tolist()
            if plan.best
            else "-"
        )
        print(
            f"  {mode:10s} {'staged' if staged else 'free':6s} {pre!s:7s} {first!s:5s}"
            f" {t:9.3f} {plan.n_solves:4d} {plan.n_reach:5d} {force:15.3f}  {where}"
        )
    tm = runs[-1].timings
    print(
        f"  (last row's stages: pre-selection {tm.preselect:.3f} s, force stage"
        f" {tm.force_stage:.3f} s, reach {tm.reach:.3f} s, NLP {tm.nlp:.3f} s,"
        f" continuous {tm.continuous:.3f} s)"
    )


def main() -> None:
    """Print the measurements."""
    law = rubber_like()
    topo = gripper_topologies.load("whole_arm_2r")
    problem, _, _ = _build_times(topo, law)
    spec = _spec(topo, law)
    result = _study_solves(spec)
    print("baseline on the same NLPs (from the same start):")
    _baseline(spec, result)
    _planning(problem)


if __name__ == "__main__":
    main()
