"""Warm starts of the co-design NLP from a previous primal–dual solution (private;
re-exported by :mod:`codesign.nlp`).

An online planner re-solves the *same* combination between control cycles while
the object's pose or its load drifts: both are parameters of the NLP (MODEL.md
§6), so nothing is rebuilt. :class:`WarmSolver` is a second IPOPT instance of
the very same expressions with IPOPT's warm-start options
(:data:`WARM_START_IPOPT`): it starts from the previous decision vector and its
bound and constraint multipliers (``x0``, ``lam_x0``, ``lam_g0``) with a small
barrier parameter instead of IPOPT's default start, which re-centres the point.
Every solve returns its primal–dual solution (:class:`PrimalDual`) for the next
one; the result is verified like any other (:func:`~codesign.nlp.verify`).

Import convention::

    import codesign as cds
    warm = cds.nlp.warm_solver(nlp)          # once per NLP
    first = warm.solve(comb, lo, hi)         # cold, keeps the multipliers
    again = warm.resolve(moved, first)       # the same contacts, the object moved
"""

from __future__ import annotations

import math
import time
import weakref
from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

from codesign._util import frozen
from codesign.errors import ModelError
from codesign.nlp._codesign import CodesignNLP, SolverInputs
from codesign.nlp._problem import CodesignResult, Combination

__all__ = ["WARM_START_IPOPT", "PrimalDual", "WarmSolve", "WarmSolver", "warm_solver"]

WARM_START_IPOPT = (
    ("warm_start_init_point", "yes"),  # start from x0 and the given multipliers
    ("warm_start_bound_push", 1e-9),  # [-] keep x0 where it is (default 1e-3)
    ("warm_start_bound_frac", 1e-9),  # [-]
    ("warm_start_slack_bound_push", 1e-9),  # [-] and the constraint slacks
    ("warm_start_slack_bound_frac", 1e-9),  # [-]
    ("warm_start_mult_bound_push", 1e-9),  # [-] and the bound multipliers
    ("mu_init", 1e-6),  # [-] barrier parameter near the previous solution's
)
"""IPOPT options of :class:`WarmSolver` (on top of the NLP's own)."""


@dataclass(frozen=True, eq=False)
class PrimalDual:
    """A primal–dual solution of the co-design NLP as IPOPT sees it.

    Parameters
    ----------
    x : ndarray (n_x,)
        Decision vector (scaled, :class:`~codesign.nlp.VariableLayout`).
    lam_x : ndarray (n_x,)
        Multipliers of the variable bounds.
    lam_g : ndarray (n_g,)
        Multipliers of the constraints.
    """

    x: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray


@dataclass(frozen=True, eq=False)
class WarmSolve:
    """One solve of :class:`WarmSolver`.

    Parameters
    ----------
    result : CodesignResult
        The verified outcome (as :meth:`CodesignNLP.solve`'s).
    solution : PrimalDual
        Where IPOPT stopped, the start of the next warm solve.
    inputs : SolverInputs
        What IPOPT received (its bounds are reused by :meth:`WarmSolver.resolve`).
    warm : bool
        Started from a previous solution (False: the NLP's ordinary cold start).
    """

    result: CodesignResult
    solution: PrimalDual
    inputs: SolverInputs
    warm: bool


class WarmSolver:
    """The co-design NLP's warm-start twin: same expressions, IPOPT's warm-start options.

    Build it with :func:`warm_solver` (once per NLP).

    Parameters
    ----------
    nlp : CodesignNLP
    ipopt : sequence of (str, value), optional
        IPOPT options on top of the NLP's and :data:`WARM_START_IPOPT`.
    """

    def __init__(self, nlp: CodesignNLP, ipopt=()):
        self.nlp = nlp
        options = dict(nlp._solver_options)
        options["ipopt"] = {**nlp._solver_options["ipopt"], **dict(WARM_START_IPOPT),
                            **dict(ipopt)}  # fmt: skip
        self.solver = ca.nlpsol("codesign_warm", "ipopt", nlp._expressions, options)

    def solve(self, comb: Combination, dims_lower=None, dims_upper=None, *, dims0=None,
              q_g0=None, gains0=None) -> WarmSolve:  # fmt: skip
        """A cold solve, exactly :meth:`CodesignNLP.solve`'s, that keeps the multipliers.

        Same arguments as :meth:`CodesignNLP.solve` (no fixed gains, not staged).
        """
        nlp = self.nlp
        inputs = nlp.solver_inputs(comb, dims_lower, dims_upper, dims0=dims0, q_g0=q_g0,
                                   gains0=gains0)  # fmt: skip
        return self._call(nlp.solver, comb, inputs, inputs.x0, None)

    def resolve(self, comb: Combination, previous: WarmSolve) -> WarmSolve:
        """Solve ``comb`` warm from ``previous`` (same cell and bounds, new parameters).

        Parameters
        ----------
        comb : Combination
            The same contacts (or others of the same topology) with the new pose,
            mass or loads: only the parameter vector changes.
        previous : WarmSolve
            A solve of this NLP: its primal–dual solution starts IPOPT, its bounds
            are kept.

        Raises
        ------
        ModelError
            If ``previous`` is not a solve of this NLP.
        """
        nlp, start = self.nlp, previous.solution
        if start.x.shape != (nlp.n_x,) or start.lam_g.shape != previous.inputs.lbg.shape:
            raise ModelError("WarmSolver.resolve: the previous solve is not one of this NLP")
        inputs = replace(previous.inputs, p=nlp.parameters(comb))
        x0 = np.clip(start.x, inputs.lbx, inputs.ubx)
        return self._call(self.solver, comb, inputs, x0, start)

    def _call(self, solver, comb, inputs: SolverInputs, x0, start) -> WarmSolve:
        """One IPOPT call, multipliers in and out; verified like :meth:`CodesignNLP.solve`."""
        extra = {} if start is None else {"lam_x0": start.lam_x, "lam_g0": start.lam_g}
        self.nlp.guard.arm(math.inf)  # both solvers share the NLP's guard: no limit, no stall rule
        begin = time.perf_counter()
        sol = solver(x0=x0, p=inputs.p, lbx=inputs.lbx, ubx=inputs.ubx, lbg=inputs.lbg,
                     ubg=inputs.ubg, **extra)  # fmt: skip
        elapsed = time.perf_counter() - begin
        stats = solver.stats()
        x = np.asarray(sol["x"]).ravel()
        status = self.nlp.guarded_status(str(stats.get("return_status", "unknown")))
        result = self.nlp._result(comb, x, bool(stats.get("success", False)), status,
                                  int(stats.get("iter_count", -1)), elapsed,
                                  float(sol["f"]))  # fmt: skip
        solution = PrimalDual(frozen(x), frozen(np.asarray(sol["lam_x"]).ravel()),
                              frozen(np.asarray(sol["lam_g"]).ravel()))  # fmt: skip
        return WarmSolve(result, solution, inputs, start is not None)


_WARM: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def warm_solver(nlp: CodesignNLP) -> WarmSolver:
    """The :class:`WarmSolver` of an NLP, built once per NLP (on first need)."""
    if nlp not in _WARM:
        _WARM[nlp] = WarmSolver(nlp)
    return _WARM[nlp]
