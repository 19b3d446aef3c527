"""How hard to try: the attempt policy of the co-design solves, and IPOPT's iteration guard
(private; re-exported by :mod:`codesign.nlp`).

Algorithm 6.1 spends almost all of its time in IPOPT, and most of that in solves
that fail. :class:`SolvePolicy` says how many starts a (combination, cell) pair
gets, how many iterations each, which outcomes earn another start, whether a
cheap geometry screen runs first, and when a solve counts as stalled.
:class:`IterationGuard` is the IPOPT iteration callback that enforces the
per-attempt limits, the stall rule and a stop request (:mod:`codesign._runtime.interrupt`)
inside IPOPT's loop.

Import convention::

    import codesign as cds
    policy = cds.nlp.SolvePolicy(max_iter=(200, 100))
"""

from __future__ import annotations

import math
import signal
from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

from codesign._runtime import interrupt as _interrupt
from codesign.errors import ModelError, RunInterrupted

__all__ = [
    "STATUS_INFEASIBLE",
    "STATUS_ITERATION_LIMIT",
    "STATUS_SCREENED",
    "STATUS_STALLED",
    "IterationGuard",
    "SolvePolicy",
    "raise_on_stop_request",
    "screen_is_final",
    "screen_rejection",
]

STATUS_ITERATION_LIMIT = "Maximum_Iterations_Exceeded"
"""An attempt that used its iterations (IPOPT's own status name, whoever stopped it)."""
STATUS_STALLED = "Stalled"
"""An attempt stopped because its constraint violation made no progress (see
:attr:`SolvePolicy.stall_window`)."""
STATUS_INFEASIBLE = "Infeasible_Problem_Detected"
"""IPOPT's status of a problem it found locally infeasible (a geometry screen that
rejects its pair ends so)."""
STATUS_SCREENED = "Screen_Infeasible"
"""A pair whose geometry NLP (the co-design NLP without its stability constraints, a
relaxation) IPOPT found locally infeasible: the full NLP was not started."""

RETRY_STATUSES = (STATUS_ITERATION_LIMIT, STATUS_STALLED)


def screen_is_final(screen, policy: SolvePolicy) -> bool:
    """Whether a screen's result rejects its pair under ``policy``.

    Locally infeasible (:data:`STATUS_INFEASIBLE`) with a least constraint violation
    above :attr:`SolvePolicy.confirm_below`; a NaN violation (untracked) counts as
    near-feasible, so the full solve decides.
    """
    return screen.status == STATUS_INFEASIBLE and screen.least_violation > policy.confirm_below


def screen_rejection(screen, where: str = "", confirmed=None):
    """The record of a pair the geometry screen rejected, from the screen's result.

    Parameters
    ----------
    screen : CodesignResult
        :meth:`CodesignNLP.screen`'s result, with status :data:`STATUS_INFEASIBLE`.
    where : str
        Where the screen ran, for the message (e.g. ``" over the union of the
        reached cells"``).
    confirmed : CodesignResult, optional
        The short full solve that confirmed a near-feasible rejection
        (:attr:`SolvePolicy.confirm_below`), for the message.

    Returns
    -------
    CodesignResult
        ``screen`` with status :data:`STATUS_SCREENED`, not a success, and the reason
        (its iterations and time are the screen's).
    """
    least = screen.least_violation
    least = f", least violation {least:.3g}" if math.isfinite(least) else ""
    then = ""
    if confirmed is not None:
        then = (
            f"; the full solve from the same start ended {confirmed.status} after "
            f"{confirmed.iterations} iterations"
        )
    return replace(screen, success=False, status=STATUS_SCREENED, message=(
        f"infeasible without the stability constraints{where} (geometry NLP: IPOPT "
        f"Infeasible_Problem_Detected{least}){then}"))  # fmt: skip


@dataclass(frozen=True)
class SolvePolicy:
    """The attempt policy of one (combination, cell) pair.

    Parameters
    ----------
    max_iter : tuple of int
        IPOPT iterations of each attempt; its length is the number of attempts
        (each from the next-best pad placement of the reach search). Default
        (200, 100): measured on the demo study, retries rescue solves that ran out
        of iterations, never ones IPOPT found infeasible.
    retry_on : tuple of str
        Final IPOPT statuses that earn another attempt (default: ran out of
        iterations, or stalled).
    screen : bool
        Solve the geometry NLP first (the same NLP without the stability
        constraints: a relaxation, ~25 iterations); a pair it finds infeasible is
        recorded as ``Screen_Infeasible`` without the full solve.
    screen_iter : int
        Iterations of the screen; one that runs out is inconclusive (the full solve
        follows), so this limit loses nothing.
    confirm_below : float
        A screen's local infeasibility is final only when the least constraint
        violation it reached exceeds this [scaled constraint units]; at or below
        it the pair is near-feasible and the full solve decides. Default 0.03:
        on the demo study at 48 samples, of 776 rejections the two whose pairs the
        reference solve finds feasible stopped at 1.7e-4 and 0.015 (the 1st and
        58th least), the others at 6.8e-4 and above; 0.03 sends about one
        rejection in six to a short full solve (``confirm_iter``).
    confirm_iter : int
        Iterations of the full solve that decides a near-feasible rejection
        (extended while promising, like any attempt); if it does not succeed the
        pair ends as ``Screen_Infeasible`` (no further attempt). Default 60: both
        pairs above are near-feasible (violation ≤ 1e-3) within 60 iterations.
    screen_union : bool
        Screen a combination once over the box of all the cells its pads reach
        (a relaxation of every cell's screen) before the cells' own: when it is
        infeasible no cell is screened again, and a cell its solution lies in
        skips its own screen. Off by default: it is a local verdict from the first
        reached cell's start, and on the demo study at 48 samples it lost 1 of
        242 feasible pairs (for 20 % fewer iterations, the same design).
    stall_window : int
        Iterations over which the least constraint violation must fall to
        ``stall_factor`` of what it was; a solve that does not is stopped as
        ``Stalled`` (and retried, like one out of iterations). 0 turns the rule off.
        It never stops a solve whose violation is below ``stall_tol``. Default 60
        iterations at factor 0.9: on the demo study no solve that succeeds has such
        a plateau (the longest, 50 iterations with < 10 % progress, is followed by
        convergence), while the ones that end out of iterations sit on theirs.
    stall_factor : float
        Required reduction of the least violation over the window, in (0, 1].
    stall_tol : float
        Violation [scaled constraint units] below which a solve is never called stalled.
    extend_to : int
        An attempt still *promising* when it reaches its limit goes on, up to this
        many iterations (0: never). Promising: its least constraint violation is at
        most ``promising_tol``, or fell to ``promising_factor`` of itself over the
        last ``stall_window`` iterations. Going on changes no iterate (the guard only
        decides when to stop), so a pair the reference solve (one attempt of
        ``extend_to`` iterations, no screen, no stall rule) finds feasible is found
        here too unless its solve stops being promising on the way; a promising
        attempt is never called stalled either. Default 3000, the reference's limit.
    promising_tol : float
        Violation [scaled constraint units] at or below which an attempt is
        near-feasible, hence promising. Default 1e-3.
    promising_factor : float
        Reduction of the least violation over ``stall_window`` iterations that makes
        an attempt promising, in (0, 1]. Default 0.5.
    """

    max_iter: tuple = (200, 100)
    retry_on: tuple = RETRY_STATUSES
    screen: bool = True
    screen_iter: int = 100
    confirm_below: float = 0.03
    confirm_iter: int = 60
    screen_union: bool = False
    stall_window: int = 60
    stall_factor: float = 0.9
    stall_tol: float = 1e-6
    extend_to: int = 3000
    promising_tol: float = 1e-3
    promising_factor: float = 0.5

    def __post_init__(self):
        limits = tuple(int(n) for n in np.atleast_1d(self.max_iter))
        if not limits or min(limits) < 1 or max(limits) > 2**31 - 1:
            raise ModelError(
                f"SolvePolicy: max_iter must be positive counts, got {self.max_iter!r}"
            )
        object.__setattr__(self, "max_iter", limits)
        object.__setattr__(self, "retry_on", tuple(str(s) for s in self.retry_on))
        if int(self.screen_iter) < 1:
            raise ModelError(f"SolvePolicy: screen_iter must be >= 1, got {self.screen_iter!r}")
        object.__setattr__(self, "screen_iter", int(self.screen_iter))
        if not float(self.confirm_below) >= 0.0:
            raise ModelError(f"SolvePolicy: confirm_below must be >= 0, got {self.confirm_below!r}")
        object.__setattr__(self, "confirm_below", float(self.confirm_below))
        if int(self.confirm_iter) < 1:
            raise ModelError(f"SolvePolicy: confirm_iter must be >= 1, got {self.confirm_iter!r}")
        object.__setattr__(self, "confirm_iter", int(self.confirm_iter))
        object.__setattr__(self, "screen_union", bool(self.screen_union))
        if int(self.stall_window) < 0:
            raise ModelError(f"SolvePolicy: stall_window must be >= 0, got {self.stall_window!r}")
        object.__setattr__(self, "stall_window", int(self.stall_window))
        if not 0.0 < float(self.stall_factor) <= 1.0:
            raise ModelError(
                f"SolvePolicy: stall_factor must be in (0, 1], got {self.stall_factor!r}"
            )
        if not float(self.stall_tol) >= 0.0:
            raise ModelError(f"SolvePolicy: stall_tol must be >= 0, got {self.stall_tol!r}")
        if not 0 <= int(self.extend_to) <= 2**31 - 1:
            raise ModelError(f"SolvePolicy: extend_to must be >= 0, got {self.extend_to!r}")
        object.__setattr__(self, "extend_to", int(self.extend_to))
        if not float(self.promising_tol) >= 0.0:
            raise ModelError(f"SolvePolicy: promising_tol must be >= 0, got {self.promising_tol!r}")
        if not 0.0 < float(self.promising_factor) <= 1.0:
            raise ModelError(
                f"SolvePolicy: promising_factor must be in (0, 1], got {self.promising_factor!r}"
            )

    @property
    def attempts(self) -> int:
        """The number of attempts."""
        return len(self.max_iter)

    def retries(self, status: str) -> bool:
        """Whether an attempt that ended with ``status`` earns another one."""
        return status in self.retry_on

    @property
    def iteration_limit(self) -> int:
        """The most IPOPT iterations any solve of this policy may take."""
        return max(*self.max_iter, self.screen_iter, self.extend_to)

    @classmethod
    def single(cls, max_iter: int) -> SolvePolicy:
        """One attempt of ``max_iter`` iterations, no screen, no stall rule (a reference)."""
        return cls(max_iter=(max_iter,), retry_on=(), screen=False, stall_window=0, extend_to=0)


class IterationGuard(ca.Callback):
    """IPOPT's iteration callback: an iteration limit, the stall rule and stop requests.

    Called by IPOPT once per iteration with the current iterate; returns 1 to end
    the solve (IPOPT then reports ``User_Requested_Stop``) and records why in
    :attr:`reason` (``"iteration_limit"``, ``"stalled"`` or ``"interrupted"``).
    Call :meth:`arm` before each solve.
    """

    def __init__(self, name: str, n_x: int, n_g: int, n_p: int):
        ca.Callback.__init__(self)
        self._sizes = {"x": n_x, "f": 1, "g": n_g, "lam_x": n_x, "lam_g": n_g, "p": n_p,
                       "lam_p": n_p}  # fmt: skip
        self._g = ca.nlpsol_out().index("g")
        self.arm(math.inf)
        self.construct(name, {})

    # ---- the Callback protocol ----
    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "stop"

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(self._sizes[ca.nlpsol_out(i)], 1)

    def get_sparsity_out(self, i):
        return ca.Sparsity.dense(1, 1)

    # ---- the rules ----
    def arm(self, limit: float, lbg=None, ubg=None, window: int = 0, factor: float = 0.5,
            tol: float = 1e-6, extend_to: int = 0, near_tol: float = 0.0,
            near_factor: float = 0.5) -> None:  # fmt: skip
        """Reset for a new solve: ``limit`` iterations, stall rule on ``(lbg, ubg)``.

        With ``extend_to`` > ``limit`` (and ``lbg``, ``ubg`` given) a solve still
        promising at ``limit`` goes on up to ``extend_to`` iterations (see
        :attr:`SolvePolicy.extend_to`; ``near_tol``, ``near_factor`` are its
        ``promising_tol``, ``promising_factor``).
        """
        self.limit, self.window, self.factor, self.tol = limit, int(window), factor, tol
        self.extend_to, self.near_tol, self.near_factor = extend_to, near_tol, near_factor
        self.lbg = None if lbg is None else np.asarray(lbg, dtype=float)
        self.ubg = None if ubg is None else np.asarray(ubg, dtype=float)
        self.iteration, self.reason, self.best, self.extended = -1, None, [], False

    def eval(self, arg):
        self.iteration += 1  # IPOPT calls once for iteration 0 (the start), then once each
        if self.lbg is not None:
            self._track(arg[self._g])
        if _interrupt.requested():
            self.reason = "interrupted"
        elif self.iteration >= self.limit:
            if self.iteration < self.extend_to and self._promising():
                self.extended = True  # going on: the iterates are the unguarded solve's
            else:
                self.reason = "iteration_limit"
        elif self.window and self.lbg is not None and self._stalled():
            self.reason = "stalled"
        return [1 if self.reason else 0]

    def _track(self, g) -> None:
        """Append the least constraint violation so far [scaled units]."""
        g = np.asarray(g, dtype=float).ravel()
        violation = float(np.max(np.maximum(self.lbg - g, 0.0) + np.maximum(g - self.ubg, 0.0),
                                 initial=0.0))  # fmt: skip
        violation = violation if math.isfinite(violation) else math.inf
        self.best.append(min(violation, self.best[-1]) if self.best else violation)

    def _promising(self) -> bool:
        """Near-feasible, or the least violation halved (``near_factor``) over the window."""
        if not self.best:
            return False
        best, n = self.best[-1], len(self.best) - 1
        if best <= self.near_tol:
            return True
        w = max(self.window, 1)
        return n >= w and best <= self.near_factor * self.best[n - w]

    def _stalled(self) -> bool:
        best, n = self.best[-1], len(self.best) - 1
        if best <= max(self.tol, self.near_tol) or n < self.window:
            return False
        return best > self.factor * self.best[n - self.window]


def raise_on_stop_request() -> None:
    """Raise :class:`~codesign.errors.RunInterrupted` if a stop was requested.

    Called after an IPOPT solve whose :class:`IterationGuard` may have ended it on
    a request (:mod:`codesign._runtime.interrupt`): a truncated solve is never a result.
    """
    if _interrupt.requested():
        signum = _interrupt.signal_number() or signal.SIGINT
        raise RunInterrupted(f"solve stopped on {signal.Signals(signum).name}", signum)
