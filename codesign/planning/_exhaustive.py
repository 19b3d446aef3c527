"""Seed 003's case E, the exhaustive discrete search: :func:`exhaustive_plan` (private;
re-exported by :mod:`codesign.planning`).

Every combination goes through the force stage (no pre-selection), the reach
search and the co-design NLP; none is pruned by its force bound and the search
does not stop early. It is the reference the pruned searches of
:class:`~codesign.planning.Planner` must agree with (case F: pre-selection and
the bound give the same best grasp), and it is as slow as the seed's 735 s
suggests: its cost is the NLP solve time times the number of combinations that
reach the NLP. The NLP solves can run on a :mod:`codesign.parallel` executor
(processes; each worker builds the NLP once through ``nlp_setup``).

Import convention::

    import codesign as cds
    plan_e = cds.planning.exhaustive_plan(nlp, scenario, dims)
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, fields, replace

import numpy as np

from codesign._util import frozen
from codesign.errors import ModelError
from codesign.nlp import CodesignNLP
from codesign.planning._planner import (
    Candidates,
    PlanGrasp,
    Planner,
    PlanOptions,
    PlanResult,
    PlanTimings,
    _why,
)
from codesign.scenario import ForceStage, ObjectScenario, total_force

__all__ = ["RowOutcome", "exhaustive_plan"]


@dataclass(frozen=True, eq=False)
class RowOutcome:
    """One combination's verdict from a worker.

    Parameters
    ----------
    row : int
        Row in the candidates.
    status, message : str
        ``Unreachable``, ``Collision``, IPOPT's status or ``Verification_Failed``.
    result : CodesignResult or None
        The NLP's verified solution (None unless it succeeded).
    """

    row: int
    status: str
    message: str
    result: object


def _subset(c: Candidates, rows: np.ndarray) -> Candidates:
    """The candidates of ``rows`` only (what a worker needs to evaluate them)."""
    fs = c.forces
    sub = {f.name: getattr(fs, f.name) for f in fields(ForceStage)}
    sub = {n: (v if n == "mu_eff" else v[rows]) for n, v in sub.items()}
    return replace(c, indices=c.indices[rows], dn_lower=c.dn_lower[rows],
                   dn_upper=c.dn_upper[rows], status=c.status[rows], message=c.message[rows],
                   forces=ForceStage(**sub), order=np.arange(len(rows)))  # fmt: skip


def _worker(nlp_setup, setup_args, options):
    """Per-process state: a :class:`Planner` on the NLP ``nlp_setup(*setup_args)`` builds."""
    return Planner(nlp_setup(*setup_args), options)


def _evaluate(planner: Planner, unit) -> list[RowOutcome]:
    """Reach search and NLP of one chunk ``(scenario, candidates, rows)``."""
    scenario, c, rows = unit
    return [_outcome(rows[s.row], s) for s in planner.evaluate(scenario, c, c.order)]


def _outcome(row: int, step) -> RowOutcome:
    ok = step.result is not None and step.result.success
    return RowOutcome(int(row), step.status, step.message, step.result if ok else None)


def exhaustive_plan(nlp: CodesignNLP, scenario: ObjectScenario, dims, free=(), free_bounds=None,
                    options: PlanOptions | None = None, *, executor=None, nlp_setup=None,
                    setup_args: tuple = (), chunk: int = 64) -> PlanResult:  # fmt: skip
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
        Runs the NLP solves in chunks of ``chunk`` combinations; needs
        ``nlp_setup``. Default: in this process, with ``nlp``.
    nlp_setup : callable, optional
        Module-level function; ``nlp_setup(*setup_args)`` builds the same NLP in
        a worker process (once per process).
    setup_args : tuple
        Picklable arguments of ``nlp_setup``.
    chunk : int
        Combinations per work unit.

    Returns
    -------
    PlanResult
        On an executor, ``n_solves`` counts the combinations that reached the
        NLP (not its restarts), ``n_reach`` is 0 and ``timings.nlp`` is the
        wall time of the parallel part. ``status`` never says
        ``Pruned_By_Bound`` or ``Not_Evaluated`` for a force-feasible reachable
        combination: each has its NLP verdict, and ``ranking`` holds every
        verified grasp.

    Raises
    ------
    ModelError
        An executor without ``nlp_setup``, or ``chunk`` < 1.
    """
    if executor is not None and nlp_setup is None:
        raise ModelError("exhaustive_plan: an executor needs nlp_setup to build the NLP there")
    if isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1:
        raise ModelError(f"exhaustive_plan: chunk must be an integer >= 1, got {chunk!r}")
    opt = replace(options or PlanOptions(), preselect=False, first_feasible=False,
                  mode="discrete")  # fmt: skip
    t_all = time.perf_counter()
    planner = Planner(nlp, opt)
    c = planner.candidates(scenario, dims, free, free_bounds)
    status, message = np.array(c.status, dtype=object), np.array(c.message, dtype=object)
    count, clock = {"reach": 0, "solves": 0}, {"reach": 0.0, "nlp": 0.0}
    start = time.perf_counter()
    if executor is None:
        steps = [_outcome(s.row, s) for s in planner.evaluate(scenario, c, c.order, count=count,
                                                               clock=clock)]  # fmt: skip
    else:
        units = [(scenario, _subset(c, rows), rows)
                 for rows in np.array_split(c.order, max(1, math.ceil(len(c.order) / chunk)))
                 if len(rows)]  # fmt: skip
        done = executor.map_units(_evaluate, units, setup=_worker,
                                  setup_args=(nlp_setup, tuple(setup_args), opt))  # fmt: skip
        steps = [s for part in done for s in part]
    t_eval = time.perf_counter() - start
    grasps, forces_found = [], np.full(len(c.indices), np.nan)
    for s in steps:
        status[s.row], message[s.row] = s.status, s.message
        if s.result is not None:
            g = PlanGrasp(s.row, frozen(c.boundary.s[c.indices[s.row]]),
                          s.result.point.geometry, total_force(s.result),
                          float(c.forces.objective[s.row]), s.result)  # fmt: skip
            grasps.append(g)
            forces_found[s.row] = g.total_force
    solves = count["solves"] if executor is None else sum(
        1 for s in steps if s.status not in ("Unreachable", "Collision"))  # fmt: skip
    ranking = tuple(sorted(grasps, key=lambda g: g.total_force))
    best = ranking[0] if ranking else None
    sampling, pre, force_time = c.timings
    reach_t, nlp_t = (clock["reach"], clock["nlp"]) if executor is None else (0.0, t_eval)
    return PlanResult(
        success=best is not None, reason="" if best is not None else _why(status, message),
        best=best, ranking=ranking, combinations=c.indices, status=frozen(status, str),
        message=frozen(message, str), force_bound=c.forces.objective,
        total_force=frozen(forces_found), n_solves=solves, n_reach=count["reach"],
        mode="discrete",
        timings=PlanTimings(sampling, pre, force_time, reach_t, nlp_t, 0.0,
                            time.perf_counter() - t_all),
    )  # fmt: skip
