"""Private: the exact-mode Lyapunov-equation block used inside the co-design NLP.

Re-exported by :mod:`codesign.stability`.

Import convention::

    import codesign as cds
"""

from __future__ import annotations

import dataclasses
from typing import Any

import casadi as ca
import numpy as np

from codesign._util import positive
from codesign.errors import ModelError
from codesign.stability._blocks import (
    ConstraintBlock,
    _symbolic_cholesky,
    _symbolic_congruence,
)

__all__ = ["LyapunovEquationBlock", "lyapunov_equation_constraints"]


@dataclasses.dataclass(frozen=True)
class LyapunovEquationBlock(ConstraintBlock):
    """The block of :func:`lyapunov_equation_constraints`; a :class:`ConstraintBlock`.

    Attributes
    ----------
    P : casadi.SX
        The certificate ``P = L Lᵀ`` (2n×2n, scaled mass-normalised coordinates).
    omega0 : float
        Time scale [rad/s].
    sigma_min : float
        Certified decay rate [1/s].
    """

    P: Any = None
    omega0: float = 1.0
    sigma_min: float = 0.0

    def initial_guess(self, D: Any, Kp: Any, Kd: Any) -> np.ndarray:
        """Cholesky factor of the numeric solution of the equation at ``(D, Kp, Kd)``.

        Falls back to :attr:`x0` (identity) when the shifted system is not Hurwitz.
        """
        from scipy.linalg import solve_continuous_lyapunov

        A = _scaled_state_matrix_numeric(D, Kp, Kd, self.omega0, self.sigma_min)
        m = A.shape[0]
        try:
            P = solve_continuous_lyapunov(A.T, -np.eye(m))
            L = np.linalg.cholesky((P + P.T) / 2)
        except (np.linalg.LinAlgError, ValueError):
            return self.x0
        pairs = [(i, j) for i in range(m) for j in range(i + 1)]
        return np.maximum(np.array([L[i, j] for i, j in pairs]), self.lbx)


def _scaled_state_matrix_numeric(D, Kp, Kd, omega0, sigma_min) -> np.ndarray:
    D, Kp, Kd = (np.asarray(X, dtype=float) for X in (D, Kp, Kd))
    n = D.shape[0]
    Li = np.linalg.inv(np.linalg.cholesky(D))
    NP, NQ = Li @ Kp @ Li.T / omega0**2, Li @ Kd @ Li.T / omega0
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-NP, -NQ]])
    return A + (sigma_min / omega0) * np.eye(2 * n)


def lyapunov_equation_constraints(
    D: Any, Kp: Any, Kd: Any, omega0: float, sigma_min: float = 0.0, eps: float = 1e-6,
    *, name: str = "lyapunov",
) -> LyapunovEquationBlock:  # fmt: skip
    r"""Exact mode inside an NLP: a Lyapunov certificate of decay rate ``σ_min``.

    In mass-normalised, time-scaled coordinates ``z = (L_Dᵀ Δq, L_Dᵀ Δq'/ω0)``,
    ``τ = ω0 t`` (``D = L_D L_Dᵀ``), the state matrix is
    ``Â = [[0, I], [−L_D⁻¹ Kp L_D⁻ᵀ/ω0², −L_D⁻¹ Kd L_D⁻ᵀ/ω0]]``. The system decays at
    least at ``σ_min`` iff ``Â + (σ_min/ω0) I`` is Hurwitz, iff the Lyapunov equation

    .. math:: (\hat{A} + \hat{σ} I)^T P + P (\hat{A} + \hat{σ} I) + I = 0

    has a solution ``P ≻ 0`` — then ``V = zᵀPz`` certifies the rate. ``P = L Lᵀ``
    with a lower-triangular ``L`` whose diagonal is ≥ ``eps`` are the variables and
    the equation's ``n(2n+1)`` entries the equality constraints. The solution is
    unique, so unlike a free LMI certificate nothing needs normalising, and the
    mass normalisation keeps it well conditioned for stiff contacts.

    Parameters
    ----------
    D, Kp, Kd : casadi.SX, shape (n, n)
        Mass, stiffness and damping matrices (expressions of decision variables).
    omega0 : float
        Time scale [rad/s], e.g. near √λmax of the mass-normalised stiffness.
    sigma_min : float
        Decay rate to certify [1/s], ≥ 0.
    eps : float
        Lower bound of ``L``'s diagonal [-].
    name : str
        Prefix of variable and constraint names.

    Returns
    -------
    LyapunovEquationBlock
    """
    omega0 = positive("lyapunov_equation_constraints", "omega0", omega0, "rad/s")
    if not float(sigma_min) >= 0:
        raise ModelError(f"lyapunov_equation_constraints: sigma_min must be >= 0 [1/s], "
                         f"got {sigma_min!r}")  # fmt: skip
    n = D.shape[0]
    m = 2 * n
    L_D = _symbolic_cholesky(D)
    NP = _symbolic_congruence(L_D, Kp) / omega0**2
    NQ = _symbolic_congruence(L_D, Kd) / omega0
    shifted = ca.vertcat(ca.horzcat(ca.SX.zeros(n, n), ca.SX.eye(n)), ca.horzcat(-NP, -NQ))
    shifted = shifted + (float(sigma_min) / omega0) * ca.SX.eye(m)
    pairs = [(i, j) for i in range(m) for j in range(i + 1)]
    x = ca.SX.sym(f"{name}.L", len(pairs))
    L = ca.SX.zeros(m, m)
    for value, (i, j) in zip(ca.vertsplit(x), pairs, strict=True):
        L[i, j] = value
    P = L @ L.T
    residual = shifted.T @ P + P @ shifted + ca.SX.eye(m)
    return LyapunovEquationBlock(
        x=x,
        x0=np.array([1.0 if i == j else 0.0 for i, j in pairs]),
        lbx=np.array([eps if i == j else -np.inf for i, j in pairs]),
        ubx=np.full(len(pairs), np.inf),
        g=ca.vertcat(*[residual[i, j] for i, j in pairs]),
        lbg=np.zeros(len(pairs)),
        ubg=np.zeros(len(pairs)),
        names=tuple(f"{name}.L[{i},{j}]" for i, j in pairs),
        g_names=tuple(f"{name}.equation[{i},{j}]" for i, j in pairs),
        P=P,
        omega0=omega0,
        sigma_min=float(sigma_min),
    )
