"""Numeric stability checks: the criterion, the state matrix, its decay rate and the
Lyapunov certificate (private; re-exported by :mod:`codesign.stability`).

Import convention::

    import codesign as cds
    from codesign.stability import criterion, decay_rate
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import math
import os
from itertools import pairwise
from typing import Any

import numpy as np
import scipy.linalg

__all__ = [
    "Criterion",
    "LyapunovCertificate",
    "criterion",
    "decay_rate",
    "lyapunov_certificate",
    "state_matrix",
]

_SYMMETRY_RTOL = 1e-10
"""Relative asymmetry of ``D`` tolerated as rounding [-]."""

_LYAPUNOV_RESIDUAL_TOL = 1e-8
"""Largest relative residual of a Lyapunov solution that still certifies [-]."""


# ---------------------------------------------------------------------------
# numeric input handling
# ---------------------------------------------------------------------------


def _matrix_stack(owner: str, name: str, value: Any) -> np.ndarray:
    """Convert ``value`` to a float array of stacked square matrices ``(..., n, n)``."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{owner}: {name} must be a real array, got {value!r}") from exc
    if arr.ndim < 2 or arr.shape[-1] != arr.shape[-2] or arr.shape[-1] == 0:
        raise ValueError(
            f"{owner}: {name} must have shape (..., n, n) with n >= 1, got shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{owner}: {name} must be finite, got non-finite entries")
    return arr


def _systems(
    owner: str, D: Any, Kp: Any, Kd: Any
) -> tuple[np.ndarray, np.ndarray, np.ndarray, tuple[int, ...]]:
    """Validate ``(D, Kp, Kd)`` and return them with their broadcast batch shape."""
    D = _matrix_stack(owner, "D", D)
    Kp = _matrix_stack(owner, "Kp", Kp)
    Kd = _matrix_stack(owner, "Kd", Kd)
    n = D.shape[-1]
    for name, arr in (("Kp", Kp), ("Kd", Kd)):
        if arr.shape[-1] != n:
            raise ValueError(
                f"{owner}: {name} must be {n}x{n} like D, got shape {arr.shape} (D: {D.shape})"
            )
    try:
        batch = np.broadcast_shapes(D.shape[:-2], Kp.shape[:-2], Kd.shape[:-2])
    except ValueError as exc:
        raise ValueError(
            f"{owner}: leading axes of D {D.shape}, Kp {Kp.shape}, Kd {Kd.shape} do not broadcast"
        ) from exc
    return D, Kp, Kd, batch


def _cholesky(owner: str, D: np.ndarray) -> np.ndarray:
    """Batched lower Cholesky factor of ``D``; ``ValueError`` unless every ``D`` is SPD."""
    scale = np.max(np.abs(D), axis=(-2, -1))
    asym = np.max(np.abs(D - np.swapaxes(D, -1, -2)), axis=(-2, -1))
    bad = asym > _SYMMETRY_RTOL * scale
    if np.any(bad):
        index = tuple(int(i) for i in np.argwhere(bad)[0]) if bad.ndim else ()
        raise ValueError(
            f"{owner}: D must be symmetric, got |D - D^T| = {float(asym[index]):.3g} "
            f"at batch index {index} (max |D| = {float(scale[index]):.3g})"
        )
    try:
        return np.linalg.cholesky(D)
    except np.linalg.LinAlgError:
        lam = np.linalg.eigvalsh(D)[..., 0]
        index = tuple(int(i) for i in np.argwhere(lam <= 0)[0]) if lam.ndim else ()
        raise ValueError(
            f"{owner}: D must be positive definite, got smallest eigenvalue "
            f"{float(lam[index]):.6g} at batch index {index}"
        ) from None


def _inverse_factor(owner: str, D: np.ndarray) -> np.ndarray:
    """Batched ``L⁻¹`` of the Cholesky factor ``D = L Lᵀ``, by forward substitution.

    The loops run over the matrix order ``n``, never over systems; each step is
    a broadcast product on contiguous batch-last ``(n, n, ...)`` arrays. Products
    with ``L⁻¹`` are then batched ``matmul`` calls.
    """
    L = np.ascontiguousarray(np.moveaxis(_cholesky(owner, D), (-2, -1), (0, 1)))
    n = L.shape[0]
    rows: list[np.ndarray] = []
    for i in range(n):
        row = np.zeros((n, *L.shape[2:]))
        row[i] = 1.0
        for k in range(i):
            row = row - L[i, k][None] * rows[k]
        rows.append(row / L[i, i][None])
    return np.moveaxis(np.stack(rows), (0, 1), (-2, -1))


def _sym(X: np.ndarray) -> np.ndarray:
    return 0.5 * (X + np.swapaxes(X, -1, -2))


def _skew(X: np.ndarray) -> np.ndarray:
    return 0.5 * (X - np.swapaxes(X, -1, -2))


def _scalar_or_array(x: np.ndarray) -> Any:
    """A 0-d result as a Python scalar, otherwise the array itself."""
    if np.ndim(x) == 0:
        return x.item()
    return x


# ---------------------------------------------------------------------------
# criterion
# ---------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Criterion:
    """Mass-normalised criterion quantities of one system or a batch of systems.

    Each field is a float (one system) or an array of the batch shape.

    Attributes
    ----------
    alpha : float or numpy.ndarray
        ``λmin(D^-1/2 Kp_s D^-1/2)`` [1/s²].
    beta : float or numpy.ndarray
        ``λmin(D^-1/2 Kd_s D^-1/2)`` [1/s].
    gamma : float or numpy.ndarray
        ``‖D^-1/2 Kp_as D^-1/2‖₂`` [1/s²].
    delta : float or numpy.ndarray
        ``‖D^-1/2 Kd_as D^-1/2‖₂`` [1/s].
    margin : float or numpy.ndarray
        ``1 − (γ² + βγδ)/(αβ²)`` when ``α, β > 0``, else ``-inf`` [-]. It is 1 for a
        symmetric system and positive exactly where the criterion certifies.
    certified : bool or numpy.ndarray
        ``α > 0`` and ``β > 0`` and ``αβ² − βγδ − γ² > 0``: the system is
        asymptotically stable (sufficient, not necessary).
    """

    alpha: Any
    beta: Any
    gamma: Any
    delta: Any
    margin: Any
    certified: Any


def _skew_norm(S: np.ndarray) -> np.ndarray:
    """Batched spectral norm ``‖S‖₂`` of skew-symmetric ``S``.

    A real skew matrix has eigenvalues ``±iσ_k`` (and 0), so ``‖S‖₂² = λmax(SᵀS)``
    and ``‖S‖_F² = 2 Σ σ_k²``; for ``n ≤ 3`` there is a single pair and
    ``‖S‖₂ = ‖S‖_F/√2`` exactly, which avoids an eigenvalue call.
    """
    n = S.shape[-1]
    if n <= 3:
        return np.sqrt(0.5 * np.sum(S * S, axis=(-2, -1)))
    gram = np.swapaxes(S, -1, -2) @ S
    return np.sqrt(np.maximum(np.linalg.eigvalsh(gram)[..., -1], 0.0))


def criterion(D: Any, Kp: Any, Kd: Any, *, workers: int | None = 1) -> Criterion:
    r"""Evaluate the stability criterion of MODEL.md §6 (vectorised).

    Parameters
    ----------
    D : array_like, shape (..., n, n)
        Symmetric positive definite inertia matrices [kg, kg·m²].
    Kp : array_like, shape (..., n, n)
        Stiffness matrices, asymmetric in general [N/m, N·m/rad].
    Kd : array_like, shape (..., n, n)
        Damping matrices, asymmetric in general [N·s/m, N·m·s/rad].
        The leading axes of ``D``, ``Kp`` and ``Kd`` broadcast against each other.
    workers : int or None, optional
        Threads to split a large batch over (``None``: one per core). numpy's
        batched ``eigvalsh`` releases the GIL, so two threads on two cores are
        nearly twice as fast; keep 1 inside process pools.

    Returns
    -------
    Criterion
        ``alpha``, ``beta``, ``gamma``, ``delta``, ``margin`` and ``certified``,
        floats for a single system, arrays of the broadcast batch shape otherwise.

    Raises
    ------
    ValueError
        If the shapes do not match, an entry is not finite, or some ``D`` is not
        symmetric positive definite.

    Notes
    -----
    With :math:`X_s = (X + X^T)/2`, :math:`X_{as} = (X - X^T)/2` and the
    mass normalisation :math:`\hat X = D^{-1/2} X D^{-1/2}`,

    .. math::

        \alpha = \lambda_{\min}(\hat K_{p,s}), \quad
        \beta = \lambda_{\min}(\hat K_{d,s}), \quad
        \gamma = \|\hat K_{p,as}\|_2, \quad
        \delta = \|\hat K_{d,as}\|_2,

    and the system is certified asymptotically stable if

    .. math::

        \alpha > 0, \quad \beta > 0, \quad
        \alpha \beta^2 - \beta \gamma \delta - \gamma^2 > 0,

    i.e. if the margin :math:`m = 1 - (\gamma^2 + \beta\gamma\delta)/(\alpha\beta^2)`
    is positive. Reason: every eigenvalue :math:`\lambda` of the state matrix,
    with unit mass-normalised eigenvector part :math:`w`, solves
    :math:`\lambda^2 + (\tilde\beta + i\tilde\delta)\lambda + (\tilde\alpha + i\tilde\gamma) = 0`
    with :math:`\tilde\alpha \ge \alpha`, :math:`\tilde\beta \ge \beta`,
    :math:`|\tilde\gamma| \le \gamma`, :math:`|\tilde\delta| \le \delta`; a monic
    complex quadratic :math:`s^2 + (a_1 + i b_1)s + (a_0 + i b_0)` has both roots
    in the open left half-plane iff :math:`a_1 > 0` and
    :math:`a_1^2 a_0 + a_1 b_1 b_0 - b_0^2 > 0`, and the worst case over the
    bounds is the criterion. With :math:`\delta = 0` it reads
    :math:`\gamma < \sqrt{\alpha}\,\beta` (seed 002); seed 001's printed
    :math:`\gamma < \sqrt{\alpha\beta}` is dimensionally wrong and is not used.

    The normalisation uses the Cholesky factor :math:`D = L L^T` instead of the
    square root: :math:`U = D^{-1/2} L` is orthogonal, so
    :math:`L^{-1} X L^{-T} = U^T (D^{-1/2} X D^{-1/2}) U` is orthogonally similar
    to :math:`D^{-1/2} X D^{-1/2}`, with the same eigenvalues, the same spectral
    norm and the same split into symmetric and skew parts. Everything is batched
    numpy (Cholesky, triangular substitution, ``eigvalsh``); no loop runs over
    systems. For :math:`n \le 3` the skew norms are :math:`\|S\|_F/\sqrt2`
    exactly (a real skew matrix has eigenvalues :math:`\pm i\sigma_k`, one pair
    when :math:`n \le 3`); above, :math:`\|S\|_2^2 = \lambda_{\max}(S^T S)`.
    """
    D, Kp, Kd, batch = _systems("criterion", D, Kp, Kd)
    alpha, beta, gamma, delta = _threaded(
        "criterion", _criterion_parts, (D, Kp, Kd), batch, workers
    )
    positive = (alpha > 0) & (beta > 0)
    certified = positive & (alpha * beta**2 - beta * gamma * delta - gamma**2 > 0)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        ratio = (gamma**2 + beta * gamma * delta) / (alpha * beta**2)
    margin = np.where(positive, 1.0 - ratio, -np.inf)
    return Criterion(
        alpha=_scalar_or_array(alpha),
        beta=_scalar_or_array(beta),
        gamma=_scalar_or_array(gamma),
        delta=_scalar_or_array(delta),
        margin=_scalar_or_array(margin),
        certified=_scalar_or_array(certified),
    )


def _criterion_parts(D: np.ndarray, Kp: np.ndarray, Kd: np.ndarray) -> tuple[np.ndarray, ...]:
    """``(α, β, γ, δ)`` of validated stacks (the vectorised core of :func:`criterion`)."""
    Linv = _inverse_factor("criterion", D)
    LinvT = np.swapaxes(Linv, -1, -2)
    # split first, so that a zero skew part stays exactly zero after normalising;
    # eigvalsh reads only the lower triangle, so rounding asymmetry is harmless
    sym_p, sym_d = Linv @ _sym(Kp) @ LinvT, Linv @ _sym(Kd) @ LinvT
    skew_p, skew_d = Linv @ _skew(Kp) @ LinvT, Linv @ _skew(Kd) @ LinvT
    lam = np.linalg.eigvalsh(np.stack(np.broadcast_arrays(sym_p, sym_d)))
    return lam[0, ..., 0], lam[1, ..., 0], _skew_norm(skew_p), _skew_norm(skew_d)


_MIN_CHUNK = 5000
"""Smallest number of systems per thread worth the thread's overhead."""


def _threaded(
    owner: str,
    fn: Any,
    arrays: tuple[np.ndarray, ...],
    batch: tuple[int, ...],
    workers: int | None,
) -> tuple[np.ndarray, ...]:
    """Apply ``fn`` (arrays of stacks → tuple of batch arrays) in ``workers`` threads.

    numpy's batched linear algebra releases the GIL, so threads over chunks of
    the flattened batch run in parallel. Results have the shape ``batch``.
    """
    if workers is None:
        workers = os.cpu_count() or 1
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"{owner}: workers must be a positive int or None, got {workers!r}")
    size = math.prod(batch)
    chunks = min(workers, size // _MIN_CHUNK)
    if chunks <= 1:
        return tuple(np.array(np.broadcast_to(r, batch), dtype=r.dtype) for r in fn(*arrays))
    flat = [np.broadcast_to(a, batch + a.shape[-2:]).reshape(-1, *a.shape[-2:]) for a in arrays]
    bounds = np.linspace(0, size, chunks + 1).astype(int)
    with concurrent.futures.ThreadPoolExecutor(chunks) as pool:
        try:
            parts = list(
                pool.map(
                    lambda lo_hi: fn(*(a[lo_hi[0] : lo_hi[1]] for a in flat)), pairwise(bounds)
                )
            )
        except ValueError:  # re-raise with the index in the whole batch, not in the chunk
            _cholesky(owner, flat[0].reshape(batch + flat[0].shape[-2:]))
            raise
    return tuple(np.concatenate(col).reshape(batch) for col in zip(*parts, strict=True))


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
    ValueError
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
    """Exact decay rate ``σ = −max Re λ(A)`` of the linearised system (vectorised).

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
    ValueError
        On mismatched shapes, non-finite entries or a ``D`` that is not SPD.

    Notes
    -----
    One batched ``numpy.linalg.eigvals`` call on the stacked state matrices
    (:func:`state_matrix`); LAPACK's ``geev`` balances each matrix, which keeps
    the eigenvalues accurate when stiffness and damping differ by many decades.
    """
    D, Kp, Kd, batch = _systems("decay_rate", D, Kp, Kd)
    (rate,) = _threaded("decay_rate", _decay_parts, (D, Kp, Kd), batch, workers)
    return _scalar_or_array(rate)


def _decay_parts(D: np.ndarray, Kp: np.ndarray, Kd: np.ndarray) -> tuple[np.ndarray]:
    lam = np.linalg.eigvals(state_matrix(D, Kp, Kd))
    return (-np.max(lam.real, axis=-1),)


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
    ValueError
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
        raise ValueError(
            f"lyapunov_certificate: takes one system, got batch shape {batch}; "
            "use decay_rate for batches"
        )
    try:
        sigma = float(sigma)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"lyapunov_certificate: sigma must be a number, got {sigma!r}") from exc
    if not math.isfinite(sigma):
        raise ValueError(f"lyapunov_certificate: sigma must be finite [1/s], got {sigma}")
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
