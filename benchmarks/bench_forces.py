"""Benchmark of codesign.forces: force distribution over all contact pairs of an ellipse.

Run with ``python -m benchmarks forces`` (or ``make bench``). The ellipse of seed
000's whole-arm example (semi-axes 120 and 80 mm) is sampled at 36 boundary
points; all 630 two-point combinations (closed form) and 2380 of the three-point
ones (the general QP / LP / IPOPT path) are solved by
:func:`~codesign.forces.distribute_forces_batch`, without and with
:func:`~codesign.forces.preselect` in front, and a naive loop of scipy SLSQP
solves runs on a subset in the same process for comparison (same objective and
constraints, world force components as variables). Prints combinations per
second and how many were feasible, and which stage decided them. Measures only;
asserts nothing.

Import convention::

    import codesign as cds
"""

from __future__ import annotations

import itertools
import time
from collections import Counter

import numpy as np
from scipy.optimize import minimize

from codesign.contact import rubber_like
from codesign.forces import (
    distribute_forces,
    distribute_forces_batch,
    friction_limit,
    gravity_wrench,
    preselect,
)
from codesign.objects import Ellipse

__all__ = ["main"]

N_SAMPLES = 36
MASS = 0.5  # object mass [kg]
F_MIN, F_MAX = 0.5, 20.0  # [N]
SLSQP_SUBSET = 63  # every 10th combination


def _slsqp(p, nu, wrench, mu, f_min, f_max):
    """The naive reference: one SLSQP solve in world components (exact Jacobians).

    Returns the objective [N²], or None when SLSQP reports failure.
    """
    k = len(p)
    n = -nu
    t = np.column_stack([-n[:, 1], n[:, 0]])
    bal = np.zeros((3, 2 * k))
    bal[0, 0::2], bal[1, 1::2], bal[2, 0::2], bal[2, 1::2] = 1.0, 1.0, -p[:, 1], p[:, 0]
    nn, tt = np.zeros((k, 2 * k)), np.zeros((k, 2 * k))
    for i in range(k):
        nn[i, 2 * i : 2 * i + 2], tt[i, 2 * i : 2 * i + 2] = n[i], t[i]
    lin = np.vstack([mu * nn - tt, mu * nn + tt, nn])
    low = np.r_[np.zeros(2 * k), np.full(k, f_min)]

    def disc(f):
        return f_max**2 - np.sum(f.reshape(k, 2) ** 2, axis=1)

    def disc_jac(f):
        jac = np.zeros((k, 2 * k))
        for i in range(k):
            jac[i, 2 * i : 2 * i + 2] = -2 * f[2 * i : 2 * i + 2]
        return jac

    cons = [
        {"type": "eq", "fun": lambda f: bal @ f + wrench, "jac": lambda f: bal},
        {"type": "ineq", "fun": lambda f: lin @ f - low, "jac": lambda f: lin},
        {"type": "ineq", "fun": disc, "jac": disc_jac},
    ]
    res = minimize(lambda f: f @ f, (n * f_min).ravel(), jac=lambda f: 2 * f, constraints=cons,
                   method="SLSQP", options={"ftol": 1e-12, "maxiter": 300})  # fmt: skip
    return res.fun if res.success else None


def _best_time(call, repeats: int = 3) -> float:
    """Least wall time [s] of ``repeats`` calls."""
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        call()
        best = min(best, time.perf_counter() - start)
    return best


def _scenario(name: str, pts, nrm, wrench, mu: float) -> None:
    m = len(pts)
    start = time.perf_counter()
    batch = distribute_forces_batch(pts, nrm, wrench, mu, F_MIN, F_MAX)
    first = time.perf_counter() - start
    t_batch = _best_time(lambda: distribute_forces_batch(pts, nrm, wrench, mu, F_MIN, F_MAX))

    def with_preselect():
        kept = preselect(pts, nrm, mu, wrench, f_min=F_MIN).feasible
        return kept, distribute_forces_batch(pts[kept], nrm[kept], wrench, mu, F_MIN, F_MAX)

    kept, after = with_preselect()
    t_pre = _best_time(with_preselect)
    t_sel = _best_time(lambda: preselect(pts, nrm, mu, wrench, f_min=F_MIN))

    subset = np.arange(0, m, m // SLSQP_SUBSET)[:SLSQP_SUBSET]
    start = time.perf_counter()
    singles = [distribute_forces(pts[j], nrm[j], wrench, mu, F_MIN, F_MAX) for j in subset]
    t_single = time.perf_counter() - start
    start = time.perf_counter()
    naive = [_slsqp(pts[j], nrm[j], wrench, mu, F_MIN, F_MAX) for j in subset]
    t_naive = time.perf_counter() - start

    agree = sum(
        (ref is not None) == bool(batch.feasible[j]) for ref, j in zip(naive, subset, strict=True)
    )
    both = [(ref, batch.objective[j]) for ref, j in zip(naive, subset, strict=True)
            if ref is not None and batch.feasible[j]]  # fmt: skip
    rel = max((abs(a - b) / b for a, b in both), default=float("nan"))
    same = sum(s.feasible == batch.feasible[j] for s, j in zip(singles, subset, strict=True))

    load = np.round(wrench, 3).tolist()
    print(f"-- {name}: {m} combinations, mu_eff = {mu:.3g}, wrench = {load} [N, N, N m]")
    decided = dict(Counter(str(s) for s in batch.solver))
    print(f"   feasible {int(batch.feasible.sum())}/{m}; decided by {decided}")
    print(f"   first call (incl. builds)      {1e3 * first:8.1f} ms")
    print(f"   batch                  {m / t_batch:10.0f} combos/s  ({1e3 * t_batch:.1f} ms)")
    print(f"   preselect alone        {m / t_sel:10.0f} combos/s  (kept {int(kept.sum())}/{m})")
    print(f"   preselect + batch      {m / t_pre:10.0f} combos/s  ({1e3 * t_pre:.1f} ms, "
          f"feasible {int(after.feasible.sum())})")  # fmt: skip
    print(f"   distribute_forces loop {len(subset) / t_single:10.0f} combos/s  (subset of "
          f"{len(subset)}; same verdicts as the batch {same}/{len(subset)})")  # fmt: skip
    print(f"   scipy SLSQP loop       {len(subset) / t_naive:10.0f} combos/s  (same subset; "
          f"verdicts agree {agree}/{len(subset)}, max rel. objective diff {rel:.1e})")  # fmt: skip


def main() -> None:
    """Print combinations per second of the force stage on the ellipse's 630 pairs."""
    boundary = Ellipse(a=0.12, b=0.08).sample(N_SAMPLES)
    combos = np.array(list(itertools.combinations(boundary.candidates, 2)))
    pts, nrm = boundary.points[combos], boundary.normals[combos]
    mu = friction_limit(rubber_like()).mu_eff
    _scenario("gravity", pts, nrm, gravity_wrench(MASS), mu)
    _scenario(
        "gravity + push + moment", pts, nrm, np.add(gravity_wrench(MASS), (1.0, 0.0, 0.2)), mu
    )
    _scenario("no load (squeeze only)", pts, nrm, np.zeros(3), mu)
    # three contacts (every third of the 7140 triples): the general QP / LP / IPOPT path
    triples = np.array(list(itertools.combinations(boundary.candidates, 3)))[::3]
    pts3, nrm3 = boundary.points[triples], boundary.normals[triples]
    _scenario("gravity, three contacts", pts3, nrm3, gravity_wrench(MASS), mu)


if __name__ == "__main__":
    main()
