"""The multi-scenario NLP of the refinement and its records, re-verified
(private; re-exported by :mod:`codesign.synthesis`).

Import convention::

    import codesign as cds
    from codesign.synthesis import SynthesisSpec, run_synthesis
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

from codesign._runtime.capture import captured
from codesign._util import reads_through
from codesign.nlp import IterationGuard, Verification, raise_on_stop_request, verify
from codesign.scenario import (
    ReachTask,
    pad_radii,
    penetration_bounds,
    reach_solver,
    world_contacts,
)
from codesign.stability import StabilityRecord
from codesign.synthesis._spec import SynthesisSpec

# ---------------------------------------------------------------------------
# refinement: one multi-scenario NLP over the best cell
# ---------------------------------------------------------------------------


def _record(name: str, doc: str) -> property:
    """A read-only attribute of :class:`RefinedScenario` read from its solution record."""
    return property(lambda self: getattr(self.verification, name), doc=doc)


@reads_through("stability", StabilityRecord)
@dataclass(frozen=True, eq=False)
class RefinedScenario:
    """One (object, combination) of the refined design, re-verified from the model.

    ``verification`` is :func:`codesign.nlp.verify`'s solution record (equilibrium,
    forces, friction, torques, eigenvalues and the criterion); its ``ok`` is
    ``success`` and its fields (``q_g``, ``gains``, ``dn``, ``slopes``, ``f_n``,
    ``f_t``, ``tau_star``, ``point``) read through. ``stability`` is its
    :class:`codesign.stability.StabilityRecord` with ``certified`` narrowed to a
    verified grasp; its fields (``margin``, ``decay_rate``, ``certified``, ``alpha``
    … ``delta``) read through. ``simulation`` is the nonlinear simulation's verdict
    (``decays``, ``grows``, ``contact lost``, ``slipped``, ``inconclusive`` (cut
    short of its horizon: not a confirmation), ``not run`` or ``failed: ...``)
    with its fitted rate and the eigenvalues' rate [1/s].
    """

    scenario: int
    object_name: str
    combination: int
    indices: np.ndarray
    verification: Verification
    simulation: str = "not run"
    simulated_rate: float = math.nan
    predicted_rate: float = math.nan

    success = _record("ok", "The refined grasp passed every check.")
    message = _record("message", "The failed checks (empty on success).")
    point = _record("point", "The grasp as a model input, ``tau_star`` set.")
    q_g = _record("q_g", "Joint configuration [rad or m].")
    gains = _record("gains", "Controller gains.")
    dn = _record("dn", "Penetrations [m].")
    slopes = _record("slopes", "Loading slopes [-].")
    f_n = _record("f_n", "Normal contact forces [N].")
    f_t = _record("f_t", "Tangential contact forces [N].")
    tau_star = _record("tau_star", "Feed-forward torques [N·m or N].")

    @property
    def stability(self) -> StabilityRecord:
        """The verification's stability record, ``certified`` only for a verified grasp."""
        record = self.verification.stability
        return replace(record, certified=bool(self.verification.ok and record.certified))


@dataclass(frozen=True, eq=False)
class RefinedDesign:
    """The refined gripper: shared dimensions for every scenario of the best cell.

    ``method`` says what was solved: ``multi-scenario NLP, shared gains``,
    ``multi-scenario NLP, per-scenario gains`` (one NLP, max worst-case margin) or
    ``common dimensions, re-solved per scenario`` (the fallback when the
    multi-scenario NLP fails: each candidate dims — each scenario's own and the
    cell centre — fixed and every scenario re-solved). ``status`` is IPOPT's
    status of the multi-scenario NLP.

    ``objective`` states what the design optimises (:data:`OBJECTIVE`; the
    fallback's is not an optimum and says so) and ``active`` names the terms
    that decide it at the optimum: the margin cap or floor, the dimensions and
    gains at a bound.
    """

    method: str
    status: str
    message: str
    success: bool
    cell: int
    dims: np.ndarray
    worst_margin: float
    iterations: int
    solve_time: float
    scenarios: tuple
    objective: str = ""
    active: tuple = ()


OBJECTIVE = (
    "lexicographic: (1) the worst-case criterion margin over the served scenarios, up to "
    "the cap 0.999; (2) at that margin, the mean over scenarios of sum|F|^2/(k f_min^2) "
    "+ 100 * [sum((dims - nominal)/range)^2 + sum(gain/scale - middle of its bounds)^2]"
)
"""The refined design's objective (criterion mode), as stored in the results file."""
FALLBACK_OBJECTIVE = (
    "none: common dimensions found by fixed-dimension solves (the multi-scenario NLP "
    "failed); the design is a feasible point, not an optimum"
)


def _objective(solvers) -> str:
    """:data:`OBJECTIVE`, or its exact-mode form (the certificate's size for the margin)."""
    if solvers.margin_nlp.options.stability == "criterion":
        return OBJECTIVE
    return OBJECTIVE.replace(
        "criterion margin over the served scenarios, up to the cap 0.999",
        "Lyapunov certificate's -trace(P)/n over the served scenarios",
    )


def _active_terms(spec, solvers, dims, cases, lo, hi, t: float,
                  status: str = "") -> tuple[str, ...]:  # fmt: skip
    """The terms that decide a refined design: the margin cap or floor, bounds at work."""
    names = spec.topology.dimension_names
    if t >= T_MAX - 1e-9:
        out = [f"worst-case margin at the cap {T_MAX}"]
    elif STAGE1_UNFINISHED in status:
        out = [f"worst-case margin {t:.6g}, not shown to be the largest: the first stage "
               "stopped short of convergence"]  # fmt: skip
    else:
        out = [f"worst-case margin {t:.6g} (below the cap {T_MAX})"]
    floor = min(t, T_MAX)
    at_floor = [f"{c.object_name}/{c.combination}" for c in cases
                if c.margin <= floor + 1e-6]  # fmt: skip
    if at_floor:
        out.append("worst margin reached by " + ", ".join(at_floor))
    free = hi > lo
    for i in np.flatnonzero(free):
        tol = 1e-7 * max(1.0, hi[i] - lo[i])
        if dims[i] <= lo[i] + tol:
            out.append(f"{names[i]} at its lower bound {lo[i]:.6g}")
        elif dims[i] >= hi[i] - tol:
            out.append(f"{names[i]} at its upper bound {hi[i]:.6g}")
    prob = solvers.problem
    gains = cases[0].gains if cases else np.zeros(0)
    for name, g, a, b in zip(solvers.model.controller.gain_names, gains, prob.gain_lower,
                             prob.gain_upper, strict=False):  # fmt: skip
        tol = 1e-7 * max(1.0, b - a)
        if g <= a + tol or g >= b - tol:
            out.append(f"{name} at its {'lower' if g <= a + tol else 'upper'} bound")
    return tuple(out)


def _shared_entries(spec, layout, share_gains: bool) -> list[np.ndarray]:
    """Positions in ``x`` one gripper shares: its non-placement dimensions (and the gains)."""
    dims = np.arange(layout.dims.start, layout.dims.stop)[spec.shared_dims]
    gains = np.arange(layout.gains.start, layout.gains.stop)
    return [dims] + ([gains] if share_gains and gains.size else [])


def _with_placement(spec, dims, lo, hi) -> tuple[np.ndarray, np.ndarray]:
    """Bounds fixing the shared dimensions at ``dims``, placement free in ``[lo, hi]``."""
    placed = np.ones(len(dims), dtype=bool)
    placed[spec.shared_dims] = False
    return np.where(placed, lo, dims), np.where(placed, hi, dims)


T_MAX = 0.999
"""Cap of the first stage's worst-case margin [-]: margins closer to 1 are not sought."""
TIE_WEIGHT = 100.0
"""Weight [-] of the tie-breaking term (:meth:`codesign.nlp.CodesignNLP.regularizer`)
in the second stage's objective, beside the mean Σ|F|²/(k f_min²). Measured on the
demo study's candidates: at 1e-2 the second stage of a grasp with no tangential load
(margin 1) ends in restoration failures from every start; at 100 it converges from
each of 3 starts to one design (dims equal to 1e-6, gains to 1e-7 of their bounds).
The forces hardly compete with it: the object's balance and ``f_min`` fix them."""
STAGE1_UNFINISHED = "first stage unfinished"
"""Marks a refinement status whose first stage stopped short of convergence (at its
iteration limit, or stalled): its worst-case margin is a floor the design meets, not
shown to be the largest (:func:`_active_terms` says so)."""
FLOOR_SLACK = 1e-7
"""How far [-] below the first stage's worst-case margin the second stage may go."""


@dataclass(frozen=True, eq=False)
class _MarginProblem:
    """The multi-scenario NLP of one refinement stage (internal).

    ``x`` stacks every scenario's variables (``n_x`` each, the co-design NLP's
    layout) and then ``t``, the worst-case margin [-]; ``f`` is the stage's
    objective; ``x0`` and the bounds are IPOPT's inputs. The expressions are SX:
    the NLPs' oracles (SX Functions) are inlined once per scenario, so IPOPT
    evaluates one flat SX graph (2.5–5× faster per iteration than calling the
    oracle through MX nodes).
    """

    x: ca.SX
    f: ca.SX
    g: ca.SX
    x0: np.ndarray
    lbx: np.ndarray
    ubx: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray


def _shared_start(data, shared) -> list[np.ndarray]:
    """The scenarios' starts with the shared entries replaced by their mean."""
    x0 = [d.x0.copy() for d in data]
    for part in shared:
        mean = np.mean([x[part] for x in x0], axis=0)
        for x in x0:
            x[part] = mean
    return x0


def _add_sharing(g, lbg, ubg, x, first, shared) -> None:
    """Append the equalities that tie a scenario's shared entries to scenario 0's."""
    for part in shared:
        g.append(x[part.tolist()] - first[part.tolist()])  # shared dimensions (and gains)
        lbg.append(np.zeros(part.size))
        ubg.append(np.zeros(part.size))


def _margin_problem(spec, solvers, combs, starts, lo, hi, share_gains, floor=None,
                    x_start=None) -> _MarginProblem:  # fmt: skip
    """One stage of the refinement over scenarios with shared dims (and gains).

    ``floor`` None: the first stage, max ``t`` with every scenario's margin ≥ t
    and ``t ≤ T_MAX``. Otherwise the second stage: every margin ≥ ``floor``,
    minimise the scenarios' mean Σ|F|² (the per-cell objective) plus
    ``TIE_WEIGHT`` times the mean tie-breaking term. In exact mode "margin" is the
    margin NLP's objective with its sign changed (the certificate's size).
    A scenario's start outside the certified region has its ``α̂`` at the bound
    0, where the margin is guarded (:attr:`codesign.stability.CriterionBlock.margin`).
    """
    mnlp = solvers.margin_nlp
    sl, oracle, forces = mnlp.layout, mnlp.oracle, solvers.nlp.oracle
    data = [mnlp.solver_inputs(c, lo, hi, **st) for c, st in zip(combs, starts, strict=True)]
    xs = [ca.SX.sym(f"x_{r}", mnlp.n_x) for r in range(len(combs))]
    t = ca.SX.sym("t")  # worst-case margin [-] (exact mode: minus the certificate's size)
    shared = _shared_entries(spec, sl, share_gains)
    g, lbg, ubg, second = [], [], [], []
    x0 = _shared_start(data, shared)
    if x_start is not None:  # the first stage's solution, slacks included
        x0 = [np.asarray(x, dtype=float).copy() for x in x_start]
    x0 = [np.clip(x, d.lbx, d.ubx) for x, d in zip(x0, data, strict=True)]
    margins = []
    for r, (x, d) in enumerate(zip(xs, data, strict=True)):
        f_r, g_r = oracle(x, ca.DM(d.p))
        g += [g_r, f_r + t]  # the scenario's constraints; its margin -f_r at least t
        lbg += [d.lbg, [-np.inf]]
        ubg += [d.ubg, [0.0]]
        margins.append(-float(oracle(ca.DM(x0[r]), d.p)[0]))
        if floor is not None:  # Σ|F|² / (k f_min²) and the tie-break
            second.append(forces(x, ca.DM(d.p))[0]
                          + TIE_WEIGHT * mnlp.regularizer(x[sl.dims], x[sl.gains]))  # fmt: skip
        if r:
            _add_sharing(g, lbg, ubg, x, xs[0], shared)
    if floor is None:  # first stage: the worst-case margin, capped
        t0 = float(np.clip(min(margins), -1.0, 1.0)) if margins else 0.0
        f, t_lo, t_hi = -t, -10.0, T_MAX
    else:  # second stage: the least squeeze and the tie-break at that margin
        t0 = t_lo = t_hi = float(floor)
        f = sum(second) / len(second)
    return _MarginProblem(
        ca.vertcat(*xs, t), f, ca.vertcat(*g),
        np.concatenate([*x0, [t0]]),
        np.concatenate([*[d.lbx for d in data], [t_lo]]),
        np.concatenate([*[d.ubx for d in data], [t_hi]]),
        np.concatenate(lbg), np.concatenate(ubg),
    )  # fmt: skip


REFINE_MAX_ITER = 3000
"""IPOPT iterations of the refinement's second stage."""
STAGE1_MAX_ITER = 300
"""IPOPT iterations of the refinement's first stage (the worst-case margin)."""


def _solve_stage(solvers, prob: _MarginProblem, floor=None, n: int | None = None, extra=None):
    """Solve one stage (:func:`_margin_problem`): (status, iterations, time, x per scenario, t).

    Both use the exact Hessian (L-BFGS stalls on the second stage's weakly curved
    directions, and from some starts calls the first one infeasible). The first
    stage may stop acceptably on its plateau (the cap is a proper KKT point when
    reachable); of the second, whose optimum is a point, only a converged solve
    counts.
    """
    mnlp = solvers.margin_nlp
    ipopt = {"print_level": 0, "sb": "yes", "tol": 1e-8,
             "hessian_approximation": "limited-memory"}  # fmt: skip
    ipopt.update(dict(mnlp.options.ipopt))
    if floor is None:
        ipopt.update(max_iter=STAGE1_MAX_ITER, acceptable_tol=1e-4, acceptable_iter=10,
                     hessian_approximation="exact")  # fmt: skip
    else:
        # starts at the first stage's solution, which sits on bounds (gains, slacks): IPOPT
        # must not push it into the interior by its default 1 % (that breaks the slacks'
        # equalities by ~1)
        ipopt.update(
            max_iter=REFINE_MAX_ITER,
            hessian_approximation="exact",
            acceptable_iter=10,
            acceptable_tol=1e-6,
            bound_push=1e-8,
            bound_frac=1e-8,
            mu_init=1e-4,
            nlp_scaling_method="none",
        )
        ipopt.update(extra or {})
    guard = IterationGuard("refine_guard", prob.x.numel(), prob.g.numel(), 0)  # stop requests
    solver = ca.nlpsol("refine", "ipopt", {"x": prob.x, "f": prob.f, "g": prob.g},
                       {"ipopt": ipopt, "print_time": False, "error_on_fail": False,
                        "iteration_callback": guard})  # fmt: skip
    start = time.perf_counter()
    sol = solver(x0=prob.x0, lbx=prob.lbx, ubx=prob.ubx, lbg=prob.lbg, ubg=prob.ubg)
    raise_on_stop_request()
    stats, x = solver.stats(), np.asarray(sol["x"]).ravel()
    n = mnlp.n_x if n is None else n  # variables per scenario
    return (str(stats.get("return_status", "unknown")), int(stats.get("iter_count", -1)),
            time.perf_counter() - start, [x[r * n : (r + 1) * n] for r in range(len(x) // n)],
            float(x[-1]))  # fmt: skip


def _canonical_starts(spec, solvers, combs, lo, hi):
    """Starts that depend on nothing but the scenarios: the pads placed with the shared
    dimensions nearest the topology's nominal ones (in the cell), gains mid-range.

    None where the pads cannot reach a scenario so.
    """
    nominal = np.clip(spec.topology.dimension_nominal, lo, hi)
    out = []
    for comb in combs:
        place = _placed(spec, solvers, comb, nominal, lo, hi)
        if place is None:
            return None
        out.append({"dims0": place.dims[0], "q_g0": place.q_g[0]})
    return out


def _placed(spec, solvers, comb, dims, lo, hi):
    """The reach search's placements of ``comb``'s pads with the shared dimensions at
    ``dims`` (placement dimensions free in the cell), or None if none reaches it."""
    pts, nrm, outline = world_contacts(comb)
    dn_lo, dn_hi = penetration_bounds(solvers.problem, 1 / np.maximum(
        comb.geometry.curvature, 1e-12), pad_radii(solvers.model, dims))  # fmt: skip
    d_lo, d_hi = _with_placement(spec, dims, lo, hi)
    place = reach_solver(solvers.nlp).search(ReachTask(pts, nrm, d_lo, d_hi, dims, comb.dn,
                                                       dn_lo, dn_hi, outline))  # fmt: skip
    return place if place.residual.size and place.residual[0] <= 0.05 else None


def _multi_scenario(spec, solvers, combs, starts, lo, hi, share_gains, base=None):
    """The stages from ``starts``, and if they fail from :func:`_canonical_starts` (with
    the forces of ``base``, the combinations at their force stage; default ``combs``).

    Returns (status, iterations, time, x per scenario or None, worst-case margin).
    """
    out = _stages(spec, solvers, combs, starts, lo, hi, share_gains)
    if out[3] is not None:
        return out
    base = combs if base is None else base
    canonical = _canonical_starts(spec, solvers, base, lo, hi)
    if canonical is None:
        return out
    again = _stages(spec, solvers, base, canonical, lo, hi, share_gains)
    return (again[0] if again[3] is not None else f"{out[0]}; from nominal: {again[0]}",
            out[1] + again[1], out[2] + again[2], again[3], again[4])  # fmt: skip


def _stages(spec, solvers, combs, starts, lo, hi, share_gains):
    """Both stages: (status, iterations, time, x per scenario or None, worst-case margin).

    The second stage starts at the first one's solution; where every start is
    already certified with margin ≥ ``T_MAX`` (the cap: nothing for the first stage
    to gain) it starts at the starts themselves.
    """
    args = (spec, solvers, combs, starts, lo, hi, share_gains)
    first = _margin_problem(*args)
    t = float(first.x0[-1])  # the starts' worst margin, clipped to [-1, 1]
    status, iters, elapsed, xs, note = "", 0, 0.0, None, ""
    if t < T_MAX:
        status, iters, elapsed, xs, t = _solve_stage(solvers, first)
        if status not in _STAGE1_USABLE:
            return status, iters, elapsed, None, t
        if status not in _CONVERGED:  # usable, but its margin is not shown to be the largest
            note = f" ({STAGE1_UNFINISHED}: {status} at worst-case margin {t:.6g})"
    floor = min(t, T_MAX) - FLOOR_SLACK
    # the second stage without its margin and stability constraints first: where its
    # optimum meets them, it is the second stage's optimum too (a relaxation's optimum
    # that is feasible is optimal), and it has none of their free slack variables
    status, it2, dt2, xs2 = _relaxed_stage(solvers, args, xs, floor)
    iters, elapsed = iters + it2, elapsed + dt2
    if xs2 is not None:
        return status + note, iters, elapsed, xs2, t
    status, it2, dt2, xs2, _ = _solve_stage(solvers, _margin_problem(*args, floor, xs), floor)
    iters, elapsed = iters + it2, elapsed + dt2
    if status not in _CONVERGED:
        return f"{status} (second stage)", iters, elapsed, None, t
    return status + note, iters, elapsed, xs2, t


RELAXED_SETTINGS = (
    {"max_iter": 1000},
    {"max_iter": 1000, "nlp_scaling_method": "gradient-based"},
    {"max_iter": 1000, "mu_init": 0.1, "bound_push": 0.01, "bound_frac": 0.01},
)
"""IPOPT settings the relaxed second stage tries in turn (over the second stage's own).

On a whole-arm grasp whose gripper base is free too, each of them failed from some
feasible starts and converged from others, always to the same point (dimensions
equal to 1e-6): the optimum is unique, IPOPT's path to it is not."""


def _relaxed_stage(solvers, args, xs, floor):
    """The second stage without the stability constraints: (status, iterations, time,
    x per scenario or None).

    The geometry NLP's variables lead the co-design NLP's in the same order, so its
    solution decodes the same way. None unless it converged and every scenario's
    numeric criterion margin at it is at least ``floor``.
    """
    spec, _, combs, starts, lo, hi, share_gains = args
    geo = solvers.nlp.screen_nlp
    sl = geo.layout
    if xs is not None:  # start where the first stage ended
        starts = [{"dims0": x[sl.dims], "q_g0": x[sl.q_g], "gains0": x[sl.gains] * sl.gain_scale}
                  for x in xs]  # fmt: skip
        combs = [replace(c, dn=x[sl.dn] * sl.dn_scale, slopes=x[sl.slopes])
                 for c, x in zip(combs, xs, strict=True)]  # fmt: skip
    data = [geo.solver_inputs(c, lo, hi, **st) for c, st in zip(combs, starts, strict=True)]
    ys = [ca.SX.sym(f"y_{r}", geo.n_x) for r in range(len(combs))]
    shared = _shared_entries(spec, sl, share_gains)
    g, lbg, ubg, terms = [], [], [], []
    y0 = _shared_start(data, shared)
    for r, (y, d) in enumerate(zip(ys, data, strict=True)):
        f_r, g_r = geo.oracle(y, ca.DM(d.p))  # Σ|F|² / (k f_min²) and the geometry
        terms.append(f_r + TIE_WEIGHT * geo.regularizer(y[sl.dims], y[sl.gains]))
        g.append(g_r)
        lbg.append(d.lbg)
        ubg.append(d.ubg)
        if r:
            _add_sharing(g, lbg, ubg, y, ys[0], shared)
    prob = _MarginProblem(
        ca.vertcat(*ys), sum(terms) / len(terms), ca.vertcat(*g),
        np.concatenate([np.clip(y, d.lbx, d.ubx) for y, d in zip(y0, data, strict=True)]),
        np.concatenate([d.lbx for d in data]), np.concatenate([d.ubx for d in data]),
        np.concatenate(lbg), np.concatenate(ubg),
    )  # fmt: skip
    iters, elapsed = 0, 0.0
    for extra in RELAXED_SETTINGS:  # the same optimum wherever one converges
        status, it, dt, ys_out, _ = _solve_stage(solvers, prob, floor, n=geo.n_x, extra=extra)
        iters, elapsed = iters + it, elapsed + dt
        if status in _CONVERGED:
            break
    else:
        return status, iters, elapsed, None
    for c, y in zip(combs, ys_out, strict=True):
        try:
            margin = verify(solvers.problem, spec.options, geo.point(c, y)).margin
        except (RuntimeError, ValueError, np.linalg.LinAlgError):
            return status, iters, elapsed, None
        if not margin >= floor:
            return status, iters, elapsed, None
    return status, iters, elapsed, ys_out


def _checked(spec, solvers, pick, point) -> RefinedScenario:
    """A refined grasp re-verified from the model: its solution record."""
    s, j, indices = pick[:3]
    try:
        record = verify(solvers.problem, spec.options, point)
    except (RuntimeError, ValueError, np.linalg.LinAlgError) as exc:
        record = Verification.failed(solvers.model, point, f"verify raised {exc}")
    return RefinedScenario(s, spec.scenarios[s].name, j, indices, record)


def _simulated(solvers, case: RefinedScenario, simulate: bool) -> RefinedScenario:
    """``case`` with the nonlinear simulation's verdict (verified grasps only)."""
    if not (simulate and case.success):
        return case
    try:
        sim = solvers.simulator.run(case.point)
    except (RuntimeError, ValueError, np.linalg.LinAlgError) as exc:
        return replace(case, simulation=f"failed: {exc}")
    return replace(case, simulation=sim.verdict, simulated_rate=sim.rate,
                   predicted_rate=sim.predicted_rate)  # fmt: skip


_CONVERGED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
_STAGE1_USABLE = (*_CONVERGED, "Maximum_Iterations_Exceeded", "Search_Direction_Becomes_Too_Small")


def _attempt(spec, solvers, picks, combs, starts, lo, hi, modes=None):
    # a pick is (scenario, combination, indices[, the combination at its force stage])
    base = [pk[3] if len(pk) > 3 else c for pk, c in zip(picks, combs, strict=True)]
    """Multi-scenario NLP (shared gains first if asked), verified; None if it fails."""
    mnlp, status, iters, elapsed = solvers.margin_nlp, "", 0, 0.0
    for share in modes or ([True, False] if spec.share_gains else [False]):
        status, it, dt, xs, _ = _multi_scenario(spec, solvers, combs, starts, lo, hi, share, base)
        iters, elapsed = iters + it, elapsed + dt
        if xs is not None:  # the second stage's optimum is the design; verify() checks it
            for x in xs:  # decode with exactly the shared values of scenario 0
                for part in _shared_entries(spec, mnlp.layout, share):
                    x[part] = xs[0][part]
            checked = tuple(_checked(spec, solvers, pk, mnlp.point(c, x))
                            for pk, c, x in zip(picks, combs, xs, strict=True))  # fmt: skip
            if all(r.success for r in checked):
                return share, status, iters, elapsed, xs[0][mnlp.layout.dims], checked
    return None, status, iters, elapsed, None, None


@dataclass(frozen=True, eq=False)
class _Trial:
    """One further combination tried with the kept ones of a refinement (a work unit).

    ``candidate`` and ``kept`` are ``(rank, (scenario, combination, indices),
    combination, start)``; ``kept`` restarts at the refined solutions, ``dims``
    are the current shared dimensions [m], ``lo``/``hi`` the cell [m].
    """

    spec: SynthesisSpec
    candidate: tuple
    kept: tuple
    dims: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    share: bool


@dataclass(frozen=True, eq=False)
class _TrialOutput:
    """What :func:`trial_unit` returns: the candidate as started and :func:`_attempt`'s
    outcome (None: no pad placement reaches it), and what the solvers printed."""

    new: tuple | None
    result: tuple | None
    log: str


def trial_unit(solvers, trial: _Trial) -> _TrialOutput:
    """Executor entry point: try one further combination with the kept ones.

    The candidate starts where the pads reach it with the current shared
    dimensions; then the enlarged multi-scenario NLP is solved and verified
    (:func:`_attempt`, the kept sharing mode only).
    """
    spec, cand, dims, lo, hi = trial.spec, trial.candidate, trial.dims, trial.lo, trial.hi
    with captured() as out:
        place = _placed(spec, solvers, cand[2], dims, lo, hi)
        new = result = None
        if place is not None:
            new = (cand[0], cand[1], replace(cand[2], dn=place.dn[0]),
                   dict(cand[3], dims0=place.dims[0], q_g0=place.q_g[0]))  # fmt: skip
            columns = zip(*[c[1:] for c in [*trial.kept, new]], strict=True)
            result = _attempt(spec, solvers, *columns, lo, hi, modes=[trial.share])
    return _TrialOutput(new, result, out.text)
