"""The numeric Lyapunov certificate of a decay rate (private; re-exported by
:mod:`codesign.stability`).

Import convention::

    import codesign as cds
    from codesign.stability import lyapunov_certificate
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import scipy.linalg

from codesign.errors import ModelError
from codesign.stability._eigen import state_matrix
from codesign.stability._numeric import _systems

__all__ = ["LyapunovCertificate", "lyapunov_certificate"]

_LYAPUNOV_RESIDUAL_TOL = 1e-8
"""Largest relative residual of a Lyapunov solution that still certifies [-]."""


@dataclasses.dataclass(frozen=True, eq=False)
class LyapunovCertificate:
    """Result of :func:`lyapunov_certificate`.

    Attributes
    ----------
    P : numpy.ndarray, shape (2n, 2n)
        Solution of ``(A + σI)ᵀP + P(A + σI) = −I`` for the state ``(q, q')``,
        symmetrised [s / (state units)²].
    min_eigenvalue : float
        ``λmin(P)``; positive iff ``A + σI`` is Hurwitz.
    certified : bool
        ``λmin(P) > 0`` and the residual is below ``1e-8``: every eigenvalue of
        ``A`` has real part ``< −σ``, i.e. the decay rate exceeds ``σ``.
    residual : float
        ``‖(A+σI)ᵀP + P(A+σI) + I‖_F / (2 ‖A+σI‖_F ‖P‖_F + ‖I‖_F)`` [-], a
        relative backward residual of the solve.
    sigma : float
        The decay rate that was tested [1/s].
    """

    P: np.ndarray
    min_eigenvalue: float
    certified: bool
    residual: float
    sigma: float


def lyapunov_certificate(D: Any, Kp: Any, Kd: Any, sigma: float = 0.0) -> LyapunovCertificate:
    """Numeric Lyapunov check that one system decays faster than ``sigma``.

    Parameters
    ----------
    D : array_like, shape (n, n)
        Symmetric positive definite inertia matrix [kg, kg·m²].
    Kp : array_like, shape (n, n)
        Stiffness matrix [N/m, N·m/rad].
    Kd : array_like, shape (n, n)
        Damping matrix [N·s/m, N·m·s/rad].
    sigma : float, optional
        Decay rate to certify [1/s]; 0 checks plain asymptotic stability.

    Returns
    -------
    LyapunovCertificate
        ``P``, ``λmin(P)``, whether it certifies, the residual and ``sigma``.

    Raises
    ------
    ModelError
        If the matrices are batched, mismatched or not finite, ``D`` is not SPD,
        or ``sigma`` is not a finite number.

    Notes
    -----
    Solves :math:`(A + \\sigma I)^T P + P (A + \\sigma I) = -I` with
    ``scipy.linalg.solve_continuous_lyapunov`` (Bartels–Stewart). The solution
    is positive definite iff every eigenvalue of ``A + σI`` has a negative real
    part, i.e. iff ``V = xᵀPx`` decays at least like ``e^{−2σt}``. This is a
    single-system check (the Schur-based solver is not batched); use
    :func:`decay_rate` for batches.
    """
    D, Kp, Kd, batch = _systems("lyapunov_certificate", D, Kp, Kd)
    if batch:
        raise ModelError(
            f"lyapunov_certificate: takes one system, got batch shape {batch}; "
            "use decay_rate for batches"
        )
    try:
        sigma = float(sigma)
    except (TypeError, ValueError) as exc:
        raise ModelError(f"lyapunov_certificate: sigma must be a number, got {sigma!r}") from exc
    if not math.isfinite(sigma):
        raise ModelError(f"lyapunov_certificate: sigma must be finite [1/s], got {sigma}")
    A = state_matrix(D, Kp, Kd) + sigma * np.eye(2 * D.shape[-1])
    Q = np.eye(A.shape[0])
    P = scipy.linalg.solve_continuous_lyapunov(A.T, -Q)
    P = 0.5 * (P + P.T)
    residual = np.linalg.norm(A.T @ P + P @ A + Q) / (
        2.0 * np.linalg.norm(A) * np.linalg.norm(P) + np.linalg.norm(Q)
    )
    if not np.all(np.isfinite(P)):
        return LyapunovCertificate(P, -math.inf, False, math.inf, sigma)
    lam_min = float(np.linalg.eigvalsh(P)[0])
    certified = bool(lam_min > 0 and residual <= _LYAPUNOV_RESIDUAL_TOL)
    return LyapunovCertificate(P, lam_min, certified, float(residual), sigma)
