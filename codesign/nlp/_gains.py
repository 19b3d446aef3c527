"""The gains-only NLP: controller gains for a given grasp geometry.

Import convention::

    import codesign as cds
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from codesign.errors import ModelError
from codesign.model import GraspModel
from codesign.stability import criterion_constraints, lyapunov_constraints

__all__ = ["GainsNLP", "GainsResult"]


@dataclass(frozen=True)
class GainsResult:
    """Outcome of a gains-only solve (IPOPT's claim; see :func:`verify` for the check).

    Attributes
    ----------
    success : bool
        IPOPT converged.
    status : str
        IPOPT's return status.
    iterations : int
        IPOPT iterations.
    gains : ndarray (n_gains,)
        Controller gains at the returned point.
    value : float
        The certified quantity at that point: the criterion margin lower bound
        [-] or the certified decay rate σ [1/s].
    solve_time : float
        Wall time [s].
    """

    success: bool
    status: str
    iterations: int
    gains: np.ndarray
    value: float
    solve_time: float


class GainsNLP:
    """Controller gains for a given grasp geometry: the last step of Algorithms 6.1/6.2.

    The gains enter the linearisation affinely and only in the gripper block,
    ``Kp = Kp0 + blkdiag(0, Kp_c(g))`` and ``Kd = Kd0 + blkdiag(0, Kd_c(g))``, so
    this small NLP takes the numeric ``D``, ``Kp0``, ``Kd0`` of a grasp linearised
    with zero gains as parameters. Built once; solved per grasp.

    Parameters
    ----------
    model : GraspModel
    gain_lower, gain_upper : array_like (n_gains,)
        Finite gain bounds.
    stability : {"criterion", "exact"}
        Criterion with margin ≥ ``margin_min``, or a Lyapunov certificate of decay
        rate ≥ ``sigma_min`` (:func:`codesign.stability.lyapunov_constraints`).
    omega0 : float
        Time scale [rad/s].
    objective : {"max", "min_gains"}
        Maximise the certified margin or decay rate, or minimise Σ (gain/bound)².
    tie : float
        With ``objective="max"``: weight [-] of a tie-break toward the upper bounds
        of the symmetric gains and the middle of the anti-symmetric ones,
        ``Σ (gain/bound − target/bound)²``, which decides where the margin leaves
        the gains free (a symmetric grasp certifies with margin 1 at any symmetric
        gains). Default 0.
    """

    def __init__(self, model: GraspModel, gain_lower, gain_upper, stability="criterion",
                 omega0=1.0, objective="max", margin_min=1e-3, sigma_min=0.0, kappa=100.0,
                 ipopt=(), tie=0.0):  # fmt: skip
        if stability not in ("criterion", "exact"):
            raise ModelError(
                f"GainsNLP: stability must be 'criterion' or 'exact', got {stability!r}"
            )
        if objective not in ("max", "min_gains"):
            raise ModelError(f"GainsNLP: objective must be 'max' or 'min_gains', got {objective!r}")
        self.model, self.stability = model, stability
        n, n_g = model.n, model.n_g
        lo = np.asarray(gain_lower, dtype=float)
        hi = np.asarray(gain_upper, dtype=float)
        self._scale = np.maximum(np.maximum(np.abs(lo), np.abs(hi)), 1e-12)
        self._lo, self._hi = lo / self._scale, hi / self._scale
        # ---- decision variables ----
        gains_hat = ca.SX.sym("gains_hat", model.controller.n_gains)  # gains / bound [-]
        # ---- parameters: the grasp linearised with zero gains ----
        D, Kp0, Kd0 = (ca.SX.sym(name, n, n) for name in ("D", "Kp0", "Kd0"))
        kp_c, kd_c = model.controller.matrices(gains_hat * self._scale)
        pad = ca.SX.zeros(3, 3)
        Kp = Kp0 + ca.diagcat(pad, kp_c) if n_g else Kp0
        Kd = Kd0 + ca.diagcat(pad, kd_c) if n_g else Kd0
        # ---- stability ----
        if stability == "criterion":
            block = criterion_constraints(D, Kp, Kd, omega0, margin_min)
            value, best = block.margin, -block.margin
        else:
            block = lyapunov_constraints(D, Kp, Kd, omega0, sigma_min, kappa=kappa)
            value, best = block.sigma, -block.sigma / omega0
        self._block = block
        J = best if objective == "max" else ca.sumsqr(gains_hat)
        if objective == "max" and tie:
            skew = np.array([k.antisymmetric for k in model.controller.gain_kinds])
            target = np.where(skew, 0.5 * (self._lo + self._hi), self._hi)
            J = J + float(tie) * ca.sumsqr(gains_hat - target)  # where the margin is flat
        x = ca.vertcat(gains_hat, block.x)
        p = ca.vertcat(ca.vec(D), ca.vec(Kp0), ca.vec(Kd0))
        opts = {"print_level": 0, "sb": "yes", "max_iter": 1000, "tol": 1e-10,
                "mu_strategy": "adaptive", "constr_viol_tol": 1e-10}  # fmt: skip
        opts.update(dict(ipopt))
        problem = {"x": x, "p": p, "f": J, "g": block.g}
        settings = {"ipopt": opts, "print_time": False, "error_on_fail": False}
        self.solver = ca.nlpsol("gains", "ipopt", problem, settings)
        self._value = ca.Function("certified_value", [x, p], [value], ["x", "p"], ["value"])
        self._n_gains = gains_hat.numel()

    def solve(self, D, Kp0, Kd0, gains0=None, fixed_gains=None) -> GainsResult:
        """Gains for the grasp with zero-gain linearisation ``(D, Kp0, Kd0)``.

        Parameters
        ----------
        D, Kp0, Kd0 : array_like (n, n)
            Mass, stiffness and damping matrices with all controller gains zero.
        gains0 : array_like (n_gains,), optional
            Initial guess (default mid-range).
        fixed_gains : array_like (n_gains,), optional
            Gains held fixed (NaN entries stay free).
        """
        lo, hi = self._lo.copy(), self._hi.copy()
        if fixed_gains is not None:
            fixed = np.asarray(fixed_gains, dtype=float) / self._scale
            mask = np.isfinite(fixed)
            lo, hi = np.where(mask, fixed, lo), np.where(mask, fixed, hi)
        g0 = 0.5 * (lo + hi) if gains0 is None else np.asarray(gains0, float) / self._scale
        g0 = np.clip(g0, lo, hi)
        kp_c, kd_c = self.model.controller.matrices(g0 * self._scale)
        n_g = self.model.n_g
        Kp_init, Kd_init = np.array(Kp0, dtype=float), np.array(Kd0, dtype=float)
        if n_g:
            Kp_init[3:, 3:] += kp_c
            Kd_init[3:, 3:] += kd_c
        try:
            x_blk = self._block.initial_guess(D, Kp_init, Kd_init)
        except (ValueError, np.linalg.LinAlgError):
            x_blk = self._block.x0
        blk = self._block
        x0 = np.clip(np.concatenate([g0, x_blk]), np.concatenate([lo, blk.lbx]),
                     np.concatenate([hi, blk.ubx]))  # fmt: skip
        p = np.concatenate([np.asarray(m, dtype=float).ravel(order="F") for m in (D, Kp0, Kd0)])
        start = time.perf_counter()
        sol = self.solver(x0=x0, p=p, lbx=np.concatenate([lo, blk.lbx]),
                          ubx=np.concatenate([hi, blk.ubx]), lbg=blk.lbg, ubg=blk.ubg)  # fmt: skip
        elapsed = time.perf_counter() - start
        stats = self.solver.stats()
        x = np.asarray(sol["x"]).ravel()
        return GainsResult(
            success=bool(stats.get("success", False)),
            status=str(stats.get("return_status", "unknown")),
            iterations=int(stats.get("iter_count", -1)),
            gains=x[: self._n_gains] * self._scale,
            value=float(self._value(x, p)),
            solve_time=elapsed,
        )
