"""Warm starts of the co-design NLP from a previous primal–dual solution (private;
re-exported by :mod:`codesign.nlp`).

An online planner re-solves the *same* combination between control cycles while
the object's pose or its load drifts: both are parameters of the NLP (docs/theory/
§6), so nothing is rebuilt. :class:`WarmSolver` is a second IPOPT instance of
the very same expressions with IPOPT's warm-start options
(:data:`WARM_START_IPOPT`): it starts from the previous decision vector and its
bound and constraint multipliers (``x0``, ``lam_x0``, ``lam_g0``) with a small
barrier parameter instead of IPOPT's default start, which re-centres the point.
Every solve returns its primal–dual solution (:class:`PrimalDual`) for the next
one; the result is verified like any other (:func:`~codesign.nlp.verify`).

A warm solve takes a few iterations of a few milliseconds, so its fixed costs count
(issue 14: a re-plan ≤ 10 ms). The warm instance therefore differs from the NLP's
own solver in how it evaluates and when it stops, never in what it solves: its
expressions go through CasADi's common-subexpression elimination (the same values,
~13 % fewer instructions in the constraint Jacobian), MUMPS does not rescale the
small KKT system, CasADi does not compute the parameter multipliers, and there is no
Python iteration callback (about 0.1 ms per iteration). It also stops at IPOPT's
``tol`` 1e-6 instead of the NLP's 1e-8: whether a grasp holds is decided by the
re-verification from the model (the criterion certified after rounding, every
limit), not by the last digits of the optimum. On the whole-arm benchmark a 0.1 N
load step then takes 2 iterations instead of 6 and a 0.1 mm pose step 4 instead of
5, with Σ|F|² within 2.3e-7 N² of the 1e-8 solve and the same grasp as a cold plan.
Without the callback a stop request (:mod:`codesign._runtime.interrupt`) cannot end a warm
solve inside IPOPT's loop; it is checked before and right after the solve instead,
which raises :class:`~codesign.errors.RunInterrupted` (a solve that saw a request is
never a result). The cold :meth:`WarmSolver.solve` is the NLP's own solver, callback
included. With ``NLPOptions(jit=True)`` the warm instance's functions are compiled
too (once per machine, :mod:`codesign.nlp._compiled`).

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
from codesign.nlp._compiled import compiled_oracle
from codesign.nlp._policy import raise_on_stop_request
from codesign.nlp._problem import CodesignResult, Combination

__all__ = [
    "WARM_START_CASADI",
    "WARM_START_IPOPT",
    "PrimalDual",
    "WarmSolve",
    "WarmSolver",
    "warm_solver",
]

WARM_START_IPOPT = (
    ("warm_start_init_point", "yes"),  # start from x0 and the given multipliers
    ("warm_start_bound_push", 1e-9),  # [-] keep x0 where it is (default 1e-3)
    ("warm_start_bound_frac", 1e-9),  # [-]
    ("warm_start_slack_bound_push", 1e-9),  # [-] and the constraint slacks
    ("warm_start_slack_bound_frac", 1e-9),  # [-]
    ("warm_start_mult_bound_push", 1e-9),  # [-] and the bound multipliers
    ("mu_init", 1e-6),  # [-] barrier parameter near the previous solution's
    ("tol", 1e-6),  # [-] IPOPT's scaled NLP error; a grasp is judged by verify (module docstring)
    ("mumps_scaling", 0),  # no rescaling of the small KKT system (-0.3 ms a solve)
    ("mumps_permuting_scaling", 0),  # [-] (the same iterates on the benchmark's changes)
)
"""IPOPT options of :class:`WarmSolver` (on top of the NLP's own)."""

WARM_START_CASADI = (
    ("iteration_callback", None),  # no Python call per iteration: stop requests after the solve
    ("calc_lam_p", False),  # the parameter multipliers are not used
)
"""CasADi ``nlpsol`` options of :class:`WarmSolver` (on top of the NLP's own; None removes)."""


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

    Build it with :func:`warm_solver` (once per NLP). Its results keep the gains
    IPOPT stopped at: the gain pin of :meth:`CodesignNLP.solve`
    (:attr:`NLPOptions.pin_gains`, a second small NLP) is not part of the online
    re-plan, whose budget is milliseconds.

    Parameters
    ----------
    nlp : CodesignNLP
    ipopt : sequence of (str, value), optional
        IPOPT options on top of the NLP's and :data:`WARM_START_IPOPT`.
    casadi : sequence of (str, value), optional
        ``nlpsol`` options on top of the NLP's and :data:`WARM_START_CASADI` (a
        value None removes the option; ``("iteration_callback", nlp.guard)`` puts
        the NLP's guard back, see the module notes).
    cse : bool
        Evaluate the expressions after common-subexpression elimination (the
        same values; False: the NLP's own expressions, as its cold solver).

    Raises
    ------
    ModelError
        If ``ipopt`` or ``casadi`` are not (name, value) pairs.
    """

    def __init__(self, nlp: CodesignNLP, ipopt=(), casadi=(), cse: bool = True):
        self.nlp = nlp
        try:
            ipopt, casadi = dict(ipopt), dict(casadi)
        except (TypeError, ValueError) as exc:
            raise ModelError(f"WarmSolver: options must be (name, value) pairs ({exc})") from exc
        options = dict(nlp._solver_options)
        for name, value in {**dict(WARM_START_CASADI), **casadi}.items():
            if value is None:
                options.pop(name, None)
            else:
                options[name] = value
        options["ipopt"] = {**nlp._solver_options["ipopt"], **dict(WARM_START_IPOPT), **ipopt}
        e = nlp._expressions  # the same NLP; CSE changes how it is evaluated, not its values
        expressions = dict(e)
        if cse:
            expressions.update(f=ca.cse(e["f"]), g=ca.cse(e["g"]))
        if nlp.options.jit:  # compiled like the NLP's own solver (codesign.nlp._compiled)
            expressions = compiled_oracle(expressions, "warm re-plan")
        self.solver = ca.nlpsol("codesign_warm", "ipopt", expressions, options)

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
        codesign.errors.RunInterrupted
            A stop was requested before or during the solve (checked before and
            right after it: the warm solver has no iteration callback).
        """
        nlp, start = self.nlp, previous.solution
        if start.x.shape != (nlp.n_x,) or start.lam_g.shape != previous.inputs.lbg.shape:
            raise ModelError("WarmSolver.resolve: the previous solve is not one of this NLP")
        raise_on_stop_request()  # a pending request: no solve to start
        inputs = replace(previous.inputs, p=nlp.parameters(comb))
        x0 = np.clip(start.x, inputs.lbx, inputs.ubx)
        return self._call(self.solver, comb, inputs, x0, start)

    def _call(self, solver, comb, inputs: SolverInputs, x0, start) -> WarmSolve:
        """One IPOPT call, multipliers in and out; verified like :meth:`CodesignNLP.solve`.

        :meth:`CodesignNLP.guarded_status` raises on a stop request right after
        the call, whichever solver ran (with or without the callback).
        """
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
