"""Riedel et al.'s (2010) case E, the exhaustive discrete search: :func:`exhaustive_plan` (private;
re-exported by :mod:`codesign.planning`).

Every combination goes through the force stage (no pre-selection), the reach
search and the co-design NLP; none is pruned by its force bound and the search
does not stop early. It is the reference the pruned searches of
:class:`~codesign.planning.Planner` must agree with (case F: pre-selection and
the bound give the same best grasp), and it is as slow as the paper's 735 s
suggests: its cost is the NLP solve time times the number of combinations that
reach the NLP, divided by the workers.

On an executor (:func:`codesign.parallel.make_executor`) the force stage runs
on the workers in pieces of :data:`~codesign.planning._stages.FORCE_CHUNK`
rows, and so do the NLPs, :data:`NLP_CHUNK` combinations per unit. The reach
search stays in this process (for pads on independent chains it is the
(sample, pad) table the screen has already built): each NLP unit carries its
combinations' reach placements, the NLP's starts, so a worker's verdict is the
one this process would give — the NLP's verdict depends on its start, and a
worker that searched the placements again from other starts (its own reach
cache, other penetration starts) was seen to disagree with it.

The NLPs run without pinning the gains of their successes
(:attr:`~codesign.nlp.NLPOptions.pin_gains`, the small gains NLP after each
verified solve: on the three-finger study about 0.24 s per success, up to 0.7 s
where it runs to its iteration limit, and about a third of the triples that
reach the NLP succeed). Pinning changes only a grasp's gains, never its success,
forces or ``Σ|F|²``, so the verdicts and the ranking are the pinning search's;
the selected grasp is then solved once more from its own starts with the pin
(the same iterates), so ``best`` is the grasp the planner gives, while the other
grasps of ``ranking`` keep the gains IPOPT returned (verified as they are).

Import convention::

    import codesign as cds
    plan_e = cds.planning.exhaustive_plan(nlp, scenario, dims)            # in this process
    with cds.parallel.make_executor(2) as pool:                            # on 2 workers
        plan_e = cds.planning.exhaustive_plan(
            nlp, scenario, dims, executor=pool,
            setup=cds.synthesis.build_solvers, setup_args=(spec,))
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from codesign._util import frozen
from codesign.errors import ArgumentError
from codesign.nlp import CodesignNLP, CodesignResult
from codesign.planning._planner import (
    PlanGrasp,
    Planner,
    PlanOptions,
    PlanResult,
    PlanTimings,
    _why,
)
from codesign.planning._stages import frozen_text, rank_grasps, solve_from
from codesign.scenario import ObjectScenario, force_stage, pad_radii, total_force

__all__ = ["NLP_CHUNK", "NLPTask", "exhaustive_plan"]

NLP_CHUNK = 8
"""Combinations per NLP work unit (about a second of IPOPT each)."""


@dataclass(frozen=True, eq=False)
class NLPTask:
    """One combination's NLP, with the starts this process found for it.

    Parameters
    ----------
    row : int
        Row in the plan's combinations.
    comb : Combination
        Contacts, object and loads (force-stage penetrations and slopes).
    dn : ndarray (a, k)
        Penetration starts [m], one row per attempt.
    dims : ndarray (a, n_dims)
        Dimension starts [m].
    q_g : ndarray (a, n_g)
        Joint starts [rad or m].
    lower, upper : ndarray (n_dims,)
        Dimension bounds [m].
    staged : bool
        :attr:`PlanOptions.staged`.
    screen, policy
        :attr:`PlanOptions.screen` and :attr:`PlanOptions.policy`: the worker solves
        as the planner in this process does.
    pin : bool
        Pin a success's gains (:func:`~codesign.planning._stages.solve_from`'s
        ``pin``); :func:`exhaustive_plan` solves without and pins the grasp it selects.
    """

    row: int
    comb: object
    dn: np.ndarray
    dims: np.ndarray
    q_g: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    staged: bool
    screen: bool = False
    policy: object = None
    pin: bool = True


@dataclass(frozen=True, eq=False)
class NLPOutcome:
    """What a worker returns for one :class:`NLPTask`.

    Parameters
    ----------
    row : int
    result : CodesignResult
        The NLP's first successful or last attempt.
    solves : int
        NLP solves done.
    seconds : float
        Their wall time in the worker [s].
    """

    row: int
    result: CodesignResult
    solves: int
    seconds: float


def _nlp_of(state) -> CodesignNLP:
    """The worker state's NLP (a ``build_solvers`` result or the NLP itself)."""
    return state if isinstance(state, CodesignNLP) else state.nlp


def nlp_unit(state, tasks) -> list[NLPOutcome]:
    """Work unit: the NLPs of ``tasks`` (list of :class:`NLPTask`) from their starts."""
    nlp, out = _nlp_of(state), []
    for t in tasks:
        count, clock = {"solves": 0}, {"nlp": 0.0}
        result = solve_from(nlp, t.comb, (t.dn, t.dims, t.q_g), t.lower, t.upper, t.staged,
                            count, clock, screen=t.screen, policy=t.policy,
                            pin=t.pin)  # fmt: skip
        out.append(NLPOutcome(t.row, result, count["solves"], clock["nlp"]))
    return out


def force_unit(state, unit):
    """Work unit: the force stage of ``(boundary, combos, scenario, pad radii [m])``."""
    boundary, combos, scenario, radii = unit
    return force_stage(boundary, combos, scenario, _nlp_of(state).problem, radii)


def exhaustive_plan(nlp: CodesignNLP, scenario: ObjectScenario, dims, free=(), free_bounds=None,
                    options: PlanOptions | None = None, *, executor=None, setup=None,
                    setup_args: tuple = ()) -> PlanResult:  # fmt: skip
    """Case E: solve every combination that the force stage and the reach search let through.

    Parameters
    ----------
    nlp : CodesignNLP
        The co-design NLP (built once).
    scenario, dims, free, free_bounds
        As :meth:`Planner.plan`.
    options : PlanOptions, optional
        Samples, attempts and tolerances; ``preselect``, ``first_feasible`` and
        ``mode`` are overridden (False, False, ``"discrete"``).
    executor : codesign.parallel.Executor, optional
        Runs the force stage and the NLPs (module notes); default: everything in
        this process, through :meth:`Planner.evaluate`.
    setup : callable, optional
        With ``executor``: module-level function; ``setup(*setup_args)`` builds,
        once per worker, ``nlp`` again (e.g. :func:`codesign.synthesis.build_solvers`
        of the spec ``nlp`` came from: its result's ``.nlp``, or a
        :class:`~codesign.nlp.CodesignNLP`).
    setup_args : tuple
        Its picklable arguments.

    Returns
    -------
    PlanResult
        ``status`` never says ``Pruned_By_Bound`` or ``Not_Evaluated`` for a
        force-feasible reachable combination: each has its NLP verdict, and
        ``ranking`` holds every verified grasp, the best first (near-ties to the
        earliest in ascending force-bound order, as the pruned search selects;
        :func:`~codesign.planning._stages.rank_grasps`); only the best has its
        gains pinned (module notes). With an executor, ``timings.nlp`` is the NLP
        time summed over the workers (and the best's pinning solve, here).

    Raises
    ------
    codesign.errors.ArgumentError
        ``executor`` without ``setup``, or ``setup_args`` not a tuple.
    """
    if executor is not None and setup is None:
        raise ArgumentError("exhaustive_plan: an executor needs setup (and setup_args) that build "
                         "the NLP in each worker")  # fmt: skip
    if not isinstance(setup_args, tuple):
        raise ArgumentError(f"exhaustive_plan: setup_args must be a tuple, got {setup_args!r}")
    opt = replace(options or PlanOptions(), preselect=False, first_feasible=False,
                  mode="discrete")  # fmt: skip
    t_all = time.perf_counter()
    planner = Planner(nlp, opt)
    stage = None
    if executor is not None:
        b, _ = planner._boundary(scenario, opt.samples)
        lo, hi = planner.bounds(dims, free, free_bounds)
        radii = pad_radii(planner.model, 0.5 * (lo + hi))

        def stage(pieces):  # the force stage's pieces on the workers
            units = [(b, piece, scenario, radii) for piece in pieces]
            return executor.map_units(force_unit, units, setup=setup, setup_args=setup_args)

    c = planner.candidates(scenario, dims, free, free_bounds, stage=stage)
    status, message = np.array(c.status, dtype=object), np.array(c.message, dtype=object)
    count, clock = {"reach": 0, "solves": 0}, {"reach": 0.0, "nlp": 0.0}
    done, tasks = _solve_all(planner, scenario, c, executor, setup, setup_args, count, clock)
    grasps, forces_found = [], np.full(len(c.indices), np.nan)
    for row, result, st, msg in done:
        status[row], message[row] = st, msg
        if result is not None and result.success:
            g = PlanGrasp(row, frozen(c.boundary.s[c.indices[row]]), result.point.geometry,
                          total_force(result), float(c.forces.objective[row]), result)  # fmt: skip
            grasps.append(g)
            forces_found[row] = g.total_force
    ranking = rank_grasps(grasps, c.order, opt.bound_tol)
    if ranking:  # the selected grasp with its gains pinned, as the planner gives it
        ranking = (_pinned(nlp, tasks[ranking[0].combination], ranking[0], count, clock),
                   *ranking[1:])  # fmt: skip
    best = ranking[0] if ranking else None
    sampling, pre, force_time = c.timings
    return PlanResult(
        success=best is not None, reason="" if best is not None else _why(status, message),
        best=best, ranking=ranking, combinations=c.indices, status=frozen_text(status),
        message=frozen_text(message), force_bound=c.forces.objective,
        total_force=frozen(forces_found), n_solves=count["solves"], n_reach=count["reach"],
        mode="discrete",
        timings=PlanTimings(sampling, pre, force_time, clock["reach"], clock["nlp"], 0.0,
                            time.perf_counter() - t_all),
    )  # fmt: skip


def _solve_all(planner, scenario, c, executor, setup, setup_args, count, clock) -> tuple:
    """Reach verdicts here, the NLPs (gains not pinned) on ``executor`` or in this process.

    Returns ``(done, tasks)``: ``(row, result, status, message)`` per combination
    through the reach search, and the :class:`NLPTask` of each row that reached
    the NLP, by row.
    """
    lo, hi, rows = c.dims_lower, c.dims_upper, np.asarray(c.order, dtype=int)
    opt = planner.options
    done, tasks = [], {}
    for first in range(0, rows.size, planner._block):
        batch = rows[first : first + planner._block]
        combs = [c.combination(scenario, int(j)) for j in batch]
        places = planner._reach(combs, lo, hi, c.dn_lower[batch], c.dn_upper[batch], count,
                                clock)  # fmt: skip
        for j, comb, place in zip(batch, combs, places, strict=True):
            out = planner.verdict(comb, place, lo, hi, c.dn_lower[j], c.dn_upper[j])
            if isinstance(out, tuple):
                done.append((int(j), None, *out))
                continue
            tasks[int(j)] = NLPTask(int(j), comb, place.dn[:out], place.dims[:out],
                                    place.q_g[:out], lo, hi, opt.staged, opt.screen, opt.policy,
                                    pin=False)  # fmt: skip
    todo = list(tasks.values())
    units = [todo[i : i + NLP_CHUNK] for i in range(0, len(todo), NLP_CHUNK)]
    if executor is None:
        results = (nlp_unit(planner.nlp, unit) for unit in units)
    else:
        results = executor.map_units(nlp_unit, units, setup=setup, setup_args=setup_args)
    for outcomes in results:
        for o in outcomes:
            count["solves"] += o.solves
            clock["nlp"] += o.seconds
            done.append((o.row, o.result, o.result.status, o.result.message))
    return done, tasks


def _pinned(nlp, task: NLPTask, grasp: PlanGrasp, count, clock) -> PlanGrasp:
    """``grasp`` solved again from its task's starts with its gains pinned.

    The solve is the one that found ``grasp`` (same NLP, starts and policy: the
    same iterates), so it succeeds with the same forces; only the gains change
    (:meth:`~codesign.nlp.CodesignNLP.solve`'s ``pin``). Should it differ anyway,
    the unpinned grasp stands.
    """
    (out,) = nlp_unit(nlp, [replace(task, pin=True)])
    count["solves"] += out.solves
    clock["nlp"] += out.seconds
    result = out.result
    if not result.success or total_force(result) != grasp.total_force:
        return grasp
    return replace(grasp, geometry=result.point.geometry, result=result)
