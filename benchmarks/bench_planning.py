"""Benchmark of Algorithm 6.2's continuous mode against denser discrete sampling.

Run with ``python -m benchmarks planning``. On seed 000's whole-arm grasp
(whole_arm_2r, n = 5; the 120 × 80 mm rubber-like ellipse under gravity, base
position free, criterion stability) it measures, side by side in one run:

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
import time

import numpy as np

import gripper_topologies
from codesign.contact import rubber_like
from codesign.model import GraspModel
from codesign.nlp import ContactSearchNLP, GraspProblem, NLPOptions, build_nlp
from codesign.objects import Ellipse
from codesign.planning import Planner, PlanOptions
from codesign.scenario import ObjectScenario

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


def main() -> None:
    """Print the measurements."""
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
