"""Seed 003's case E, the exhaustive discrete search: :func:`exhaustive_plan` (private;
re-exported by :mod:`codesign.planning`).

Every combination goes through the force stage (no pre-selection), the reach
search and the co-design NLP; none is pruned by its force bound and the search
does not stop early. It is the reference the pruned searches of
:class:`~codesign.planning.Planner` must agree with (case F: pre-selection and
the bound give the same best grasp), and it is as slow as the seed's 735 s
suggests: its cost is the NLP solve time times the number of combinations that
reach the NLP.

Import convention::

    import codesign as cds
    plan_e = cds.planning.exhaustive_plan(nlp, scenario, dims)
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from codesign._util import frozen
from codesign.nlp import CodesignNLP
from codesign.planning._planner import (
    PlanGrasp,
    Planner,
    PlanOptions,
    PlanResult,
    PlanTimings,
    _why,
)
from codesign.scenario import ObjectScenario, total_force

__all__ = ["exhaustive_plan"]


def exhaustive_plan(nlp: CodesignNLP, scenario: ObjectScenario, dims, free=(), free_bounds=None,
                    options: PlanOptions | None = None) -> PlanResult:  # fmt: skip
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

    Returns
    -------
    PlanResult
        ``status`` never says ``Pruned_By_Bound`` or ``Not_Evaluated`` for a
        force-feasible reachable combination: each has its NLP verdict, and
        ``ranking`` holds every verified grasp.

    Notes
    -----
    It runs in this process: the NLP starts are the reach placements this
    planner found (for pads on independent chains, its (sample, pad) table), and
    the NLP's verdict depends on its start; a worker process that searched the
    placements again from other starts was seen to disagree with it.
    """
    opt = replace(options or PlanOptions(), preselect=False, first_feasible=False,
                  mode="discrete")  # fmt: skip
    t_all = time.perf_counter()
    planner = Planner(nlp, opt)
    c = planner.candidates(scenario, dims, free, free_bounds)
    status, message = np.array(c.status, dtype=object), np.array(c.message, dtype=object)
    count, clock = {"reach": 0, "solves": 0}, {"reach": 0.0, "nlp": 0.0}
    steps = list(planner.evaluate(scenario, c, c.order, count=count, clock=clock))
    grasps, forces_found = [], np.full(len(c.indices), np.nan)
    for s in steps:
        status[s.row], message[s.row] = s.status, s.message
        if s.result is not None and s.result.success:
            g = PlanGrasp(s.row, frozen(c.boundary.s[c.indices[s.row]]),
                          s.result.point.geometry, total_force(s.result),
                          float(c.forces.objective[s.row]), s.result)  # fmt: skip
            grasps.append(g)
            forces_found[s.row] = g.total_force
    ranking = tuple(sorted(grasps, key=lambda g: g.total_force))
    best = ranking[0] if ranking else None
    sampling, pre, force_time = c.timings
    return PlanResult(
        success=best is not None, reason="" if best is not None else _why(status, message),
        best=best, ranking=ranking, combinations=c.indices, status=frozen(status, str),
        message=frozen(message, str), force_bound=c.forces.objective,
        total_force=frozen(forces_found), n_solves=count["solves"], n_reach=count["reach"],
        mode="discrete",
        timings=PlanTimings(sampling, pre, force_time, clock["reach"], clock["nlp"], 0.0,
                            time.perf_counter() - t_all),
    )  # fmt: skip
