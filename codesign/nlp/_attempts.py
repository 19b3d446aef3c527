"""One pair under an attempt policy: the solve loop Algorithms 6.1 and 6.2 and the grasp
region maps share (private; re-exported by :mod:`codesign.nlp`).

:func:`solve_with_policy` takes a combination, the starts to try (one per reach
placement, best first) and a :class:`~codesign.nlp.SolvePolicy`, and runs the
policy's geometry screen and attempts: the synthesis per (combination, cell), the
planner per combination and the grasp-region map per contact pair all solve
through it, so the same pair gets the same verdict in each.

Import convention::

    import codesign as cds
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from codesign.errors import ArgumentError
from codesign.nlp._codesign import CodesignNLP
from codesign.nlp._policy import (
    STATUS_INFEASIBLE,
    SolvePolicy,
    screen_is_final,
    screen_rejection,
)
from codesign.nlp._problem import CodesignResult, Combination

__all__ = ["PolicyOutcome", "solve_with_policy"]


@dataclass(frozen=True, eq=False)
class PolicyOutcome:
    """What :func:`solve_with_policy` returns.

    Parameters
    ----------
    result : CodesignResult
        The first successful attempt, or the last one (a screen's rejection
        included).
    iterations : int
        IPOPT iterations of every screen and attempt.
    attempts : int
        Starts tried.
    solve_time : float
        Wall time of the screens and attempts [s].
    solves : int
        IPOPT calls (screens count).
    """

    result: CodesignResult
    iterations: int
    attempts: int
    solve_time: float
    solves: int


def solve_with_policy(nlp: CodesignNLP, policy: SolvePolicy, comb: Combination, starts, lo, hi,
                      *, gains0=None, staged: bool = False, screened: bool = False,
                      pin: bool = True) -> PolicyOutcome:  # fmt: skip
    """Solve one pair from its starts as ``policy`` says.

    Per start (at most ``policy.attempts``): the geometry screen when the policy
    asks for it, then the full NLP within the attempt's iterations, its stall rule
    and its extension (:class:`SolvePolicy`); the next start only after a status
    the policy retries. A start the screen finds locally infeasible ends the pair
    as ``Screen_Infeasible`` — at once when the screen stopped farther from
    feasible than :attr:`SolvePolicy.confirm_below`, else after a full solve of
    at most :attr:`SolvePolicy.confirm_iter` iterations (extended while
    promising) that did not succeed.

    Parameters
    ----------
    nlp : CodesignNLP
    policy : SolvePolicy
    comb : Combination
        The pair's contacts and loads; its ``slopes`` start every attempt.
    starts : tuple of array_like
        ``(dn (a, k) [m], dims (a, n_dims) [m], q_g (a, n_g) [rad or m])``: the reach
        placements in the order to try (``a`` ≥ 1).
    lo, hi : array_like (n_dims,)
        Dimension bounds [m].
    gains0 : array_like (n_gains,), optional
        Initial gains (e.g. a neighbouring cell's solution).
    staged : bool
        Fix penetrations and slopes (see :meth:`CodesignNLP.solve`).
    screened : bool
        The first start is known to pass the screen (a relaxation already solved):
        it is not screened again.
    pin : bool
        :meth:`CodesignNLP.solve`'s ``pin``: False leaves a success's gains unpinned.

    Returns
    -------
    PolicyOutcome
    """
    dn, dims, q_g = (np.asarray(v, dtype=float) for v in starts)
    n_try = min(policy.attempts, len(dn))
    if n_try < 1:
        raise ArgumentError("solve_with_policy: needs at least one start")
    iterations, elapsed, solves, result, a = 0, 0.0, 0, None, 0
    for a in range(n_try):
        start = replace(comb, dn=dn[a])
        near = None  # a near-feasible screen rejection, which the full solve decides
        if policy.screen and not (screened and a == 0):
            screen = nlp.screen(start, lo, hi, dims0=dims[a], q_g0=q_g[a],
                                max_iter=policy.screen_iter)  # fmt: skip
            iterations, elapsed, solves = (iterations + screen.iterations,
                                           elapsed + screen.solve_time, solves + 1)  # fmt: skip
            if screen_is_final(screen, policy):
                result = screen_rejection(screen)
                break
            if screen.status == STATUS_INFEASIBLE:
                near = screen
        # a near-feasible rejection gets a short full solve (extended while promising)
        limit = policy.max_iter[a] if near is None else min(policy.max_iter[a],
                                                            policy.confirm_iter)  # fmt: skip
        result = nlp.solve(start, lo, hi, dims0=dims[a], q_g0=q_g[a], gains0=gains0,
                           staged=staged, max_iter=limit, stall=policy, pin=pin)  # fmt: skip
        iterations, elapsed, solves = (iterations + result.iterations,
                                       elapsed + result.solve_time, solves + 1)  # fmt: skip
        if near is not None and not result.success:
            result = screen_rejection(near, confirmed=result)  # the screen's verdict stands
            break
        if result.success or not policy.retries(result.status):
            break
    return PolicyOutcome(result, iterations, a + 1, elapsed, solves)
