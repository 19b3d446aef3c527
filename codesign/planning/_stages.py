"""Stages the planners share: the chunked force stage, the NLP from given reach
placements and the ranking of grasps (private; used by
:class:`~codesign.planning.Planner` and :func:`~codesign.planning.exhaustive_plan`).

:func:`chunked_force_stage` cuts the force stage into pieces of
:data:`FORCE_CHUNK` rows (its LP certificates cost more than linearly in the
rows of one call) that can run on a process pool; :func:`solve_from` is the NLP
of one combination from given starts, the same in this process and in a
worker; :func:`rank_grasps` breaks near-ties of ``Σ|F|²`` by the search order,
so that the exhaustive and the pruned search select the same grasp.

Import convention::

    import codesign as cds
"""

from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np

from codesign._util import frozen
from codesign.errors import ArgumentError
from codesign.nlp import (
    STATUS_INFEASIBLE,
    CodesignNLP,
    CodesignResult,
    SolvePolicy,
    screen_is_final,
    screen_rejection,
    solve_with_policy,
)
from codesign.scenario import (
    STATUS_PRESELECT,
    CombinationSet,
    ForceStage,
    ObjectScenario,
    force_stage,
)

__all__ = ["FORCE_CHUNK", "chunked_force_stage", "frozen_text", "rank_grasps", "solve_from"]

_DEFAULT_POLICY = SolvePolicy()  # its screen rule (confirm_below) for the policy-less path


def frozen_text(values) -> np.ndarray:
    """``frozen(values, str)`` of strings, each distinct one converted once.

    A plan's status and message arrays have a row per combination (148,824 on the
    three-finger study) but few distinct strings; numpy's conversion of an object
    array to ``str`` costs about 50 ms there, this a third of it. The result is
    the same array (values, shape and dtype).

    Parameters
    ----------
    values : array_like of str
    """
    if isinstance(values, np.ndarray) and values.dtype.kind == "U":
        return frozen(values, str)
    arr = np.asarray(values, dtype=object)
    words: dict = {}
    codes = np.fromiter((words.setdefault(v, len(words)) for v in arr.ravel()), dtype=np.intp,
                        count=arr.size)  # fmt: skip
    out = np.array(list(words), dtype=str)[codes].reshape(arr.shape)
    out.setflags(write=False)
    return out


def solve_from(nlp: CodesignNLP, comb, starts, lo, hi, staged: bool, count=None,
               clock=None, *, screen: bool = False, policy: SolvePolicy | None = None,
               pin: bool = True) -> CodesignResult:  # fmt: skip
    """The NLP of one combination from its reach placements, one start after the other.

    Parameters
    ----------
    nlp : CodesignNLP
    comb : Combination
    starts : tuple of ndarray
        ``(dn (a, k) [m], dims (a, n_dims) [m], q_g (a, n_g) [rad or m])``, the
        placements in the order to try (``a`` ≥ 1).
    lo, hi : ndarray (n_dims,)
        Dimension bounds [m].
    staged : bool
        :attr:`PlanOptions.staged`.
    count, clock : dict, optional
        ``solves`` and ``nlp`` [s] accumulated (a screen counts as a solve).
    screen : bool
        :attr:`PlanOptions.screen`: each start's geometry NLP first
        (:meth:`CodesignNLP.screen`); a start it finds locally infeasible is not
        solved in full (``Screen_Infeasible``) and the next start is tried — unless
        the screen stopped within :attr:`SolvePolicy.confirm_below` of feasible:
        then the full solve decides (``Screen_Infeasible`` again if it fails).
    policy : SolvePolicy, optional
        :attr:`PlanOptions.policy`: solve as the synthesis does
        (:func:`codesign.nlp.solve_with_policy`: the policy's screen, attempts,
        iteration limits, stall rule and extension; ``screen`` is then ignored).
        Default: every start in turn, each to IPOPT's own ``max_iter``.
    pin : bool
        :meth:`CodesignNLP.solve`'s ``pin``: False leaves a success's gains as IPOPT
        returned them (same verdict, grasp and ``Σ|F|²``; the pin changes only the
        gains), for a search that pins only the grasp it selects.

    Returns
    -------
    CodesignResult
        The first successful attempt, or the last one.
    """
    dn, dims, q_g = (np.asarray(v, dtype=float) for v in starts)
    if not len(dn):
        raise ArgumentError("solve_from: needs at least one start")
    if policy is not None:
        start = time.perf_counter()
        out = solve_with_policy(nlp, policy, comb, (dn, dims, q_g), lo, hi, staged=staged,
                                pin=pin)  # fmt: skip
        if count is not None:
            count["solves"] += out.solves
        if clock is not None:
            clock["nlp"] += time.perf_counter() - start
        return out.result
    result = None
    for a in range(len(dn)):
        start = time.perf_counter()
        attempt = replace(comb, dn=dn[a])
        result, near = None, None
        if screen:
            found = nlp.screen(attempt, lo, hi, dims0=dims[a], q_g0=q_g[a])
            if count is not None:
                count["solves"] += 1
            if screen_is_final(found, _DEFAULT_POLICY):
                result = screen_rejection(found)
            elif found.status == STATUS_INFEASIBLE:
                near = found  # near-feasible: the full solve decides
        if result is None:
            result = nlp.solve(attempt, lo, hi, dims0=dims[a], q_g0=q_g[a], staged=staged,
                               pin=pin)  # fmt: skip
            if count is not None:
                count["solves"] += 1
            if near is not None and not result.success:
                result = screen_rejection(near, confirmed=result)  # the screen's verdict stands
        if clock is not None:
            clock["nlp"] += time.perf_counter() - start
        if result.success:
            break
    return result


def rank_grasps(grasps, order, tol: float) -> tuple:
    """The grasps by ascending ``Σ|F|²``, the best first; near-ties go to the search order.

    The best grasp is, among those within ``tol`` (relative) of the least
    ``Σ|F|²``, the one whose combination comes first in ``order`` (ascending
    force bound): the pruned search stops at it, so an exhaustive search that
    ranks this way selects the same grasp when several are equally light (the
    three-finger cube has dozens within 1e-8 N² of each other). Continuous-mode
    grasps (combination -1) come after the discrete ones in such a tie.

    Parameters
    ----------
    grasps : iterable of PlanGrasp
    order : ndarray of int
        Rows in search order.
    tol : float
        Relative tolerance [-] (:attr:`PlanOptions.bound_tol`).
    """
    ranking = sorted(grasps, key=lambda g: g.total_force)
    if len(ranking) < 2:
        return tuple(ranking)
    where = {int(j): i for i, j in enumerate(np.asarray(order, dtype=int))}
    least = ranking[0].total_force
    tied = [g for g in ranking if g.total_force <= least * (1 + tol) + 1e-300]
    best = min(tied, key=lambda g: (where.get(g.combination, math.inf), g.total_force))
    return (best, *[g for g in ranking if g is not best])


FORCE_CHUNK = 2000
"""Rows per force-stage call: the LP certificates of larger batches cost more than linearly."""


def chunked_force_stage(boundary, combos: CombinationSet, scenario: ObjectScenario, problem,
                        radii, chunk: int | None = None, run=None) -> ForceStage:  # fmt: skip
    """:func:`~codesign.scenario.force_stage` of the kept rows, ``chunk`` rows per call.

    Parameters
    ----------
    boundary, combos, scenario, problem, radii
        As :func:`~codesign.scenario.force_stage`.
    chunk : int, optional
        Rows per call; default :data:`FORCE_CHUNK`.
    run : callable, optional
        ``run(pieces) -> list of ForceStage``: solves the pieces, each a
        ``CombinationSet`` of kept rows, e.g. on a process pool; default one
        after the other in this process.

    Returns
    -------
    ForceStage
        Over every row of ``combos``; the rows not kept are ``Preselect_Rejected``
        with their reasons, as :func:`~codesign.scenario.force_stage` gives them.
    """
    chunk = FORCE_CHUNK if chunk is None else chunk
    if isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1:
        raise ArgumentError(f"chunked_force_stage: chunk must be an integer >= 1, got {chunk!r}")
    idx = np.asarray(combos.indices)
    m, k = idx.shape
    todo = np.flatnonzero(combos.kept)
    parts = [todo[i : i + chunk] for i in range(0, todo.size, chunk)]
    pieces = [CombinationSet(idx[r], np.ones(r.size, dtype=bool), ("feasible",) * r.size)
              for r in parts]  # fmt: skip
    if run is None:
        stages = [force_stage(boundary, piece, scenario, problem, radii) for piece in pieces]
    else:
        stages = list(run(pieces))
    shapes = {"f_n": (k,), "f_t": (k,), "forces": (k, 2), "objective": (), "dn": (k,),
              "slopes": (k,), "pad_centres": (k, 2), "approach": (k, 2)}  # fmt: skip
    out = {name: np.full((m, *shape), np.nan) for name, shape in shapes.items()}
    status = np.full(m, STATUS_PRESELECT, dtype=object)
    reason = np.array(combos.reasons, dtype=object).reshape(m)
    feasible = np.zeros(m, dtype=bool)
    for r, st in zip(parts, stages, strict=True):
        feasible[r], status[r], reason[r] = st.feasible, st.status, st.reason
        for name in shapes:
            out[name][r] = getattr(st, name)
    return ForceStage(frozen(feasible, bool), frozen_text(status), frozen_text(reason),
                      **{name: frozen(v) for name, v in out.items()},
                      mu_eff=problem.friction_cone())  # fmt: skip
