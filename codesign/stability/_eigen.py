"""The ground truth: the state matrix, its decay rate and a rounding-sound stability
verdict (private; re-exported by :mod:`codesign.stability`).

Import convention::

    import codesign as cds
    from codesign.stability import decay_rate, stability_verdict
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from codesign.stability._criterion import criterion
from codesign.stability._numeric import (
    _PHI_MAX,
    _eig_bound,
    _finite_or_inf,
    _fro,
    _inverse_factor,
    _normaliser,
    _product_bound,
    _scalar_or_array,
    _systems,
    _threaded,
)

__all__ = ["StabilityVerdict", "decay_rate", "stability_verdict", "state_matrix"]


# ---------------------------------------------------------------------------
# eigenvalues: the ground truth
# ---------------------------------------------------------------------------


def state_matrix(D: Any, Kp: Any, Kd: Any) -> np.ndarray:
    """First-order state matrix of ``D q'' + Kd q' + Kp q = 0`` (vectorised).

    Parameters
    ----------
    D : array_like, shape (..., n, n)
        Symmetric positive definite inertia matrices [kg, kg·m²].
    Kp : array_like, shape (..., n, n)
        Stiffness matrices [N/m, N·m/rad].
    Kd : array_like, shape (..., n, n)
        Damping matrices [N·s/m, N·m·s/rad].

    Returns
    -------
    numpy.ndarray, shape (..., 2n, 2n)
        ``A = [[0, I], [−D⁻¹Kp, −D⁻¹Kd]]`` for the state ``(q, q')`` [1/s, 1/s²].

    Raises
    ------
    ModelError
        On mismatched shapes, non-finite entries or a ``D`` that is not SPD.
    """
    D, Kp, Kd, batch = _systems("state_matrix", D, Kp, Kd)
    n = D.shape[-1]
    Linv = _inverse_factor("state_matrix", D)
    K = np.concatenate(np.broadcast_arrays(Kp, Kd), axis=-1)  # (..., n, 2n)
    lower = -(np.swapaxes(Linv, -1, -2) @ (Linv @ K))  # −D⁻¹ [Kp, Kd]
    A = np.zeros((*batch, 2 * n, 2 * n))
    A[..., :n, n:] = np.eye(n)
    A[..., n:, :] = lower
    return A


def decay_rate(D: Any, Kp: Any, Kd: Any, *, workers: int | None = 1) -> Any:
    """Decay rate ``σ = −max Re λ(A)`` of the linearised system (vectorised).

    Parameters
    ----------
    D : array_like, shape (..., n, n)
        Symmetric positive definite inertia matrices [kg, kg·m²].
    Kp : array_like, shape (..., n, n)
        Stiffness matrices [N/m, N·m/rad].
    Kd : array_like, shape (..., n, n)
        Damping matrices [N·s/m, N·m·s/rad].
    workers : int or None, optional
        Threads to split a large batch over (``None``: one per core).

    Returns
    -------
    float or numpy.ndarray
        ``σ`` [1/s] for each system: positive iff asymptotically stable, negative
        for a growing mode. Float for a single system.

    Raises
    ------
    ModelError
        On mismatched shapes, non-finite entries or a ``D`` that is not SPD.

    Notes
    -----
    One batched ``numpy.linalg.eigvals`` call on the stacked state matrices
    (:func:`state_matrix`); LAPACK's ``geev`` balances each matrix, which keeps
    the eigenvalues accurate when stiffness and damping differ by many decades.

    The value is a float64 estimate: its error is of the order of
    ``κ(V)·u·‖A‖`` (``V`` the eigenvectors, ``u = 2⁻⁵³``), so a growth rate of,
    say, 1e-8 1/s beside ``‖A‖ ≈ 1e8`` may come out with either sign. For a
    verdict that accounts for rounding use :func:`stability_verdict`, whose
    ``decay_rate_lower``/``decay_rate_upper`` enclose the exact value.
    """
    D, Kp, Kd, batch = _systems("decay_rate", D, Kp, Kd)
    (rate,) = _threaded("decay_rate", _decay_parts, (D, Kp, Kd), batch, workers)
    return _scalar_or_array(rate)


def _decay_parts(D: np.ndarray, Kp: np.ndarray, Kd: np.ndarray) -> tuple[np.ndarray]:
    lam = np.linalg.eigvals(state_matrix(D, Kp, Kd))
    return (-np.max(lam.real, axis=-1),)


@dataclasses.dataclass(frozen=True)
class StabilityVerdict:
    """Result of :func:`stability_verdict`: the decay rate with a rigorous enclosure.

    Each field is a float, bool or str (one system) or an array of the batch shape.

    Attributes
    ----------
    decay_rate : float or numpy.ndarray
        ``σ̂ = −max Re λ̂`` of the float64 eigenvalues (:func:`decay_rate` up to
        rounding) [1/s].
    decay_rate_lower, decay_rate_upper : float or numpy.ndarray
        Bounds of the exact decay rate of the given matrices,
        ``decay_rate_lower ≤ −max Re λ(A) ≤ decay_rate_upper`` [1/s].
    eigenvalue_error : float or numpy.ndarray
        Radius ``r`` of the Bauer–Fike discs around the computed eigenvalues that
        contain every exact eigenvalue (``inf`` if the computed eigenvectors are
        numerically dependent, e.g. for a defective ``A``) [1/s].
    verdict : str or numpy.ndarray of str
        ``"stable"`` if ``decay_rate_lower > 0`` or :func:`criterion` certifies the
        system (then ``decay_rate_lower`` is at least 0), ``"unstable"`` if
        ``decay_rate_upper < 0``, ``"indeterminate"`` otherwise.
    stable : bool or numpy.ndarray
        ``verdict == "stable"``: asymptotically stable despite rounding.
    """

    decay_rate: Any
    decay_rate_lower: Any
    decay_rate_upper: Any
    eigenvalue_error: Any
    verdict: Any
    stable: Any


def stability_verdict(D: Any, Kp: Any, Kd: Any, *, workers: int | None = 1) -> StabilityVerdict:
    r"""Decay rate with a rigorous rounding enclosure, and a sound stability verdict.

    The sound companion of :func:`decay_rate`: ``decay_rate``'s sign is a float64
    estimate, and a growth rate below the eigenvalue rounding error (about
    :math:`\kappa(V) u \|A\|`, e.g. :math:`10^{-8}` beside :math:`\|A\| = 10^8`)
    is invisible to it; here the verdict is "stable" only when every exact
    eigenvalue of ``A`` is provably in the open left half-plane.

    Parameters
    ----------
    D : array_like, shape (..., n, n)
        Symmetric positive definite inertia matrices [kg, kg·m²].
    Kp : array_like, shape (..., n, n)
        Stiffness matrices [N/m, N·m/rad].
    Kd : array_like, shape (..., n, n)
        Damping matrices [N·s/m, N·m·s/rad].
    workers : int or None, optional
        Threads to split a large batch over (``None``: one per core).

    Returns
    -------
    StabilityVerdict
        ``decay_rate``, its bounds, the eigenvalue error radius, the ``verdict``
        ("stable", "indeterminate", "unstable") and ``stable``.

    Raises
    ------
    ModelError
        On mismatched shapes, non-finite entries or a ``D`` that is not SPD.

    Notes
    -----
    Let :math:`\hat Y = \mathrm{fl}(-T^T (T [K_p, K_d]))` be the computed lower
    block of :func:`state_matrix` (:math:`T = \mathrm{fl}(L^{-1})`) and
    :math:`Y = -D^{-1}[K_p, K_d]` the exact one. A posteriori,
    :math:`Y - \hat Y = -D^{-1}(D\hat Y + K)`, so

    .. math::

        \|Y - \hat Y\|_F \le \|D^{-1}\|_2 \left(\|\mathrm{fl}(D\hat Y + K)\|_F
            + c_n \| |D||\hat Y| + |K| \|_F\right),
        \qquad \|D^{-1}\|_2 \le \frac{\|T\|_F^2}{1 - \varphi},

    with :math:`D^{-1} = T^T B^{-1} T`, :math:`\|B - I\|_2 \le \varphi` as in
    :func:`criterion`. The state is rescaled by an exact power of two,
    :math:`A_s = S^{-1} A S`, :math:`S = \mathrm{diag}(I, sI)`,
    :math:`s \approx \|\hat Y_p\|^{1/2}`, which leaves the eigenvalues unchanged
    and balances the eigenvectors of stiff systems. For the computed
    eigenpairs :math:`\hat A_s \hat V \approx \hat V \hat\Lambda` (``eig``, any
    accuracy) and :math:`R = \hat A_s \hat V - \hat V \hat\Lambda`,

    .. math::

        A_s = \hat V (\hat\Lambda + F) \hat V^{-1}, \quad
        F = \hat V^{-1}\left(R + (A_s - \hat A_s)\hat V\right), \quad
        \|F\|_2 \le r = \frac{\|R\|_F + e_R + \|A_s - \hat A_s\|_F\,\sigma_{\max}(\hat V)}
                             {\sigma_{\min}(\hat V)},

    with :math:`e_R = 2c_{2n} \| |\hat A_s||\hat V| + |\hat V||\hat\Lambda| \|_F`
    the rounding of :math:`R` (complex arithmetic) and the singular values of
    :math:`\hat V` lowered/raised by the SVD's backward error
    :math:`p_{2n} u\,\sigma_{\max}`. By Bauer–Fike for the diagonal
    :math:`\hat\Lambda`, every exact eigenvalue lies in a disc of radius
    :math:`r` about some :math:`\hat\lambda_i`; by continuity along
    :math:`\hat\Lambda + tF`, a connected component of :math:`k` discs holds
    :math:`k` eigenvalues. Hence

    .. math::

        \hat\sigma - r \;\le\; -\max \operatorname{Re}\lambda(A) \;\le\;
        \hat\sigma + (4n - 1)\, r,

    the right side because the component of the rightmost disc spans at most
    :math:`(2k - 1) r \le (4n - 1) r` to its left. A defective or nearly
    defective ``A`` (critical damping) has :math:`\sigma_{\min}(\hat V) \approx 0`
    and :math:`r = \infty`; such a system is still called stable when the
    rounding-sound :func:`criterion` certifies it (a sufficient condition, so
    :math:`\sigma > 0`). The cost is about three times that of :func:`decay_rate`
    (``eig`` with vectors, an SVD, a few products and the criterion).
    """
    D, Kp, Kd, batch = _systems("stability_verdict", D, Kp, Kd)
    sigma, radius = _threaded("stability_verdict", _verdict_parts, (D, Kp, Kd), batch, workers)
    n = D.shape[-1]
    with np.errstate(invalid="ignore"):
        lower = sigma - radius
        upper = sigma + (4 * n - 1) * radius
    # the criterion is a second, independent sufficient condition, sound in float64
    # too; it covers defective A (critical damping), where the eigenvectors fail
    certified = np.asarray(criterion(D, Kp, Kd, workers=workers).certified)
    lower = np.where(certified, np.maximum(lower, 0.0), lower)
    stable = (lower > 0) | certified
    verdict = np.where(stable, "stable", np.where(upper < 0, "unstable", "indeterminate"))
    return StabilityVerdict(
        decay_rate=_scalar_or_array(sigma),
        decay_rate_lower=_scalar_or_array(lower),
        decay_rate_upper=_scalar_or_array(upper),
        eigenvalue_error=_scalar_or_array(radius),
        verdict=_scalar_or_array(verdict),
        stable=_scalar_or_array(stable),
    )


def _verdict_parts(D: np.ndarray, Kp: np.ndarray, Kd: np.ndarray) -> tuple[np.ndarray, ...]:
    """``(σ̂, r)`` of validated stacks (the vectorised core of :func:`stability_verdict`)."""
    n = D.shape[-1]
    T, phi = _normaliser("stability_verdict", D)
    K = np.concatenate(np.broadcast_arrays(Kp, Kd), axis=-1)  # (..., n, 2n)
    Y = -(np.swapaxes(T, -1, -2) @ (T @ K))  # −D⁻¹ [Kp, Kd], as in state_matrix
    batch = Y.shape[:-2]
    residual = D @ Y + K
    spread = np.abs(D) @ np.abs(Y) + np.abs(K)
    c = _product_bound(n)
    res_p = _fro(residual[..., :n]) + c * _fro(spread[..., :n])
    res_d = _fro(residual[..., n:]) + c * _fro(spread[..., n:])
    with np.errstate(divide="ignore", invalid="ignore"):
        inv_norm = np.where(phi < _PHI_MAX, _fro(T) ** 2 / (1.0 - phi), np.inf)
        size = _fro(Y[..., :n])
        exponent = np.where((size > 0) & np.isfinite(size), np.round(0.5 * np.log2(size)), 0.0)
    s = np.exp2(np.clip(exponent, -400, 400))[..., None, None]
    A = np.zeros((*batch, 2 * n, 2 * n))
    A[..., :n, n:] = s * np.eye(n)
    A[..., n:, :n] = Y[..., :n] / s
    A[..., n:, n:] = Y[..., n:]
    with np.errstate(invalid="ignore", over="ignore"):
        err_A = inv_norm * np.hypot(res_p / s[..., 0, 0], res_d)  # ‖A_s − Â_s‖_F
    lam, V = np.linalg.eig(A)
    R = A @ V - V * lam[..., None, :]
    absV = np.abs(V)
    err_R = 2.0 * _product_bound(2 * n) * _fro(np.abs(A) @ absV + absV * np.abs(lam)[..., None, :])
    sv = np.linalg.svd(V, compute_uv=False)
    slack = _eig_bound(2 * n) * sv[..., 0]
    s_min, s_max = sv[..., -1] - slack, sv[..., 0] + slack
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        radius = np.where(s_min > 0, (_fro(R) + err_R + err_A * s_max) / s_min, np.inf)
    return -np.max(lam.real, axis=-1), _finite_or_inf(radius)
