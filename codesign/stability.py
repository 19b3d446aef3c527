"""Stability of the linearised grasp: criterion, eigenvalues, Lyapunov and NLP encodings.

The linearised grasp dynamics ``D q'' + Kd q' + Kp q = 0`` (MODEL.md §4) with a
symmetric positive definite inertia ``D`` [kg, kg·m²], an asymmetric stiffness
``Kp`` [N/m, N·m/rad] and a damping ``Kd`` [N·s/m, N·m·s/rad] (symmetric plus the
controller's skew part) is checked here in three independent ways (MODEL.md §6):

- :func:`criterion`: the sufficient criterion of seed 000 / seed 002 in the
  corrected form ``α β² − β γ δ − γ² > 0`` with its dimensionless margin
  (seed 001's printed ``γ < √(αβ)`` is a misprint and is *not* used);
- :func:`state_matrix` and :func:`decay_rate`: the ground truth, the eigenvalues
  of ``A = [[0, I], [−D⁻¹Kp, −D⁻¹Kd]]``;
- :func:`lyapunov_certificate`: a numeric Lyapunov certificate of a decay rate.

All three are vectorised over any leading axes of stacked ``(..., n, n)``
matrices (the Lyapunov check takes one system). For the co-design NLPs the module
also provides smooth CasADi encodings, each returned as a :class:`ConstraintBlock`
(its own decision variables, bounds, initial guess and constraints) that a
builder concatenates with :meth:`ConstraintBlock.concat` and hands to
``ca.nlpsol``:

- :func:`psd_cholesky`: ``X ⪰ 0`` as ``X = L Lᵀ`` with a lower-triangular slack;
- :func:`criterion_constraints`: the criterion, non-dimensional (:class:`CriterionBlock`);
- :func:`lyapunov_constraints`: the exact mode, a Lyapunov certificate of a decay
  rate ``σ`` in descriptor form (:class:`LyapunovBlock`).

Import convention::

    import codesign as cds
    from codesign.stability import criterion, decay_rate

    c = criterion(D, Kp, Kd)         # c.alpha, c.beta, c.gamma, c.delta, c.margin, c.certified
    sigma = decay_rate(D, Kp, Kd)    # [1/s], > 0 iff asymptotically stable
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import math
import os
from itertools import pairwise
from typing import Any

import casadi as ca
import numpy as np
import scipy.linalg

__all__ = [
    "ConstraintBlock",
    "Criterion",
    "CriterionBlock",
    "LyapunovBlock",
    "LyapunovCertificate",
    "criterion",
    "criterion_constraints",
    "decay_rate",
    "lyapunov_certificate",
    "lyapunov_constraints",
    "psd_cholesky",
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


# ---------------------------------------------------------------------------
# CasADi building blocks
# ---------------------------------------------------------------------------

_SYMBOLIC = (ca.SX, ca.MX)


@dataclasses.dataclass(frozen=True, eq=False)
class ConstraintBlock:
    """Decision variables and constraints that one encoding adds to an NLP.

    A builder stacks blocks (:meth:`concat`) after its own variables and
    constraints: ``x = vertcat(x_own, block.x)``, ``g = vertcat(g_own, block.g)``,
    and the bounds and initial guess likewise.

    Attributes
    ----------
    x : casadi.SX or casadi.MX, shape (n_x, 1)
        The block's new decision variables (a column of symbols).
    x0 : numpy.ndarray, shape (n_x,)
        Initial guess of ``x``.
    lbx, ubx : numpy.ndarray, shape (n_x,)
        Bounds of ``x`` (``±inf`` where free).
    g : casadi.SX or casadi.MX, shape (n_g, 1)
        Constraint expressions, in ``x`` and in whatever ``D``, ``Kp``, ``Kd``
        depend on (other decision variables or parameters).
    lbg, ubg : numpy.ndarray, shape (n_g,)
        Bounds of ``g`` (equal for an equality).
    names : tuple of str
        One name per entry of ``x``, e.g. ``"criterion.alpha_hat"`` or
        ``"criterion.alpha.L[2,1]"``; unique within a block.
    g_names : tuple of str
        One name per entry of ``g``, for reading constraint values and multipliers.
    """

    x: Any
    x0: np.ndarray
    lbx: np.ndarray
    ubx: np.ndarray
    g: Any
    lbg: np.ndarray
    ubg: np.ndarray
    names: tuple[str, ...]
    g_names: tuple[str, ...]

    def __post_init__(self) -> None:
        if not isinstance(self.x, _SYMBOLIC) or not self.x.is_column():
            raise ValueError(f"ConstraintBlock: x must be a CasADi SX/MX column, got {self.x!r}")
        if not self.x.is_valid_input():
            raise ValueError("ConstraintBlock: x must consist of symbols only (an nlpsol input)")
        if not isinstance(self.g, type(self.x)) or not (self.g.is_column() or self.g.numel() == 0):
            raise ValueError(
                f"ConstraintBlock: g must be a column of the same type as x "
                f"({type(self.x).__name__}), got {type(self.g).__name__}"
            )
        n_x, n_g = self.x.numel(), self.g.numel()
        for name, n_expected in (
            ("x0", n_x),
            ("lbx", n_x),
            ("ubx", n_x),
            ("lbg", n_g),
            ("ubg", n_g),
        ):
            arr = np.asarray(getattr(self, name), dtype=float).reshape(-1)
            if arr.size != n_expected:
                raise ValueError(
                    f"ConstraintBlock: {name} must have {n_expected} entries, got {arr.size}"
                )
            object.__setattr__(self, name, arr)
        if len(self.names) != n_x or len(self.g_names) != n_g:
            raise ValueError(
                f"ConstraintBlock: need {n_x} names and {n_g} g_names, "
                f"got {len(self.names)} and {len(self.g_names)}"
            )
        if len(set(self.names)) != n_x:
            dup = sorted({s for s in self.names if self.names.count(s) > 1})
            raise ValueError(f"ConstraintBlock: variable names must be unique, repeated: {dup}")
        if np.any(self.lbx > self.ubx) or np.any(self.lbg > self.ubg):
            raise ValueError("ConstraintBlock: every lower bound must be <= its upper bound")

    @property
    def n_x(self) -> int:
        """Number of decision variables."""
        return int(self.x.numel())

    @property
    def n_g(self) -> int:
        """Number of constraints."""
        return int(self.g.numel())

    @staticmethod
    def concat(*blocks: ConstraintBlock) -> ConstraintBlock:
        """Stack blocks into one (variables, bounds, guesses, constraints, names).

        Parameters
        ----------
        *blocks : ConstraintBlock
            At least one block, all of SX or all of MX.

        Returns
        -------
        ConstraintBlock
            A plain :class:`ConstraintBlock` with everything in the given order.

        Raises
        ------
        ValueError
            If no block is given, the symbol types are mixed, or variable names repeat.
        """
        if not blocks:
            raise ValueError("ConstraintBlock.concat: need at least one block, got none")
        kinds = {type(b.x) for b in blocks}
        if len(kinds) != 1:
            raise ValueError(
                f"ConstraintBlock.concat: cannot mix SX and MX blocks, got "
                f"{sorted(k.__name__ for k in kinds)}"
            )
        kind = kinds.pop()
        gs = [b.g for b in blocks if b.n_g]
        return ConstraintBlock(
            x=ca.vertcat(*[b.x for b in blocks]),
            x0=np.concatenate([b.x0 for b in blocks]),
            lbx=np.concatenate([b.lbx for b in blocks]),
            ubx=np.concatenate([b.ubx for b in blocks]),
            g=ca.vertcat(*gs) if gs else kind(0, 1),
            lbg=np.concatenate([b.lbg for b in blocks]),
            ubg=np.concatenate([b.ubg for b in blocks]),
            names=tuple(s for b in blocks for s in b.names),
            g_names=tuple(s for b in blocks for s in b.g_names),
        )

    def index(self, name: str) -> int:
        """Position of the variable ``name`` in :attr:`x`.

        Raises
        ------
        ValueError
            If no variable has that name.
        """
        try:
            return self.names.index(name)
        except ValueError:
            raise ValueError(
                f"ConstraintBlock: no variable named {name!r}; names start with "
                f"{list(self.names[:6])}"
            ) from None

    def value(self, x: Any, name: str) -> float:
        """Read the variable ``name`` from a numeric value of this block's :attr:`x`.

        Parameters
        ----------
        x : array_like, shape (n_x,)
            A numeric value of :attr:`x` (e.g. the block's slice of a solution).
        name : str
            A variable name from :attr:`names`.

        Returns
        -------
        float
            The value of that variable.
        """
        arr = np.asarray(x, dtype=float).reshape(-1)
        if arr.size != self.n_x:
            raise ValueError(
                f"ConstraintBlock.value: x must have {self.n_x} entries, got {arr.size}"
            )
        return float(arr[self.index(name)])


@dataclasses.dataclass(frozen=True, eq=False)
class CriterionBlock(ConstraintBlock):
    """The criterion encoding of :func:`criterion_constraints`; a :class:`ConstraintBlock`.

    Attributes
    ----------
    alpha_hat : casadi.SX or casadi.MX
        Decision variable ``α̂ ≤ α/ω0²`` [-].
    beta_hat : casadi.SX or casadi.MX
        Decision variable ``β̂ ≤ β/ω0`` [-].
    g_hat : casadi.SX or casadi.MX
        Decision variable ``ĝ = γ̂/β̂`` [-], the ratio of MODEL.md's divided form.
    d_hat : casadi.SX or casadi.MX
        Decision variable ``d̂ = δ̂/β̂`` [-].
    gamma_hat, delta_hat : casadi.SX or casadi.MX
        The expressions ``γ̂ = ĝβ̂ ≥ γ/ω0²`` and ``δ̂ = d̂β̂ ≥ δ/ω0`` [-].
    margin : casadi.SX or casadi.MX
        ``1 − (γ̂² + β̂γ̂δ̂)/(α̂β̂²) = 1 − (ĝ² + β̂ĝd̂)/α̂`` [-], a lower bound of
        the true margin at a feasible point, usable as an objective (the
        constraints imply ``α̂ > 0``).
    omega0 : float
        Time scale of the non-dimensionalisation [rad/s].
    eps : float
        Cholesky diagonal bound and strictness of the scalar inequality [-].
    beta_min : float
        Lower bound of ``β̂`` [-].
    """

    alpha_hat: Any
    beta_hat: Any
    g_hat: Any
    d_hat: Any
    gamma_hat: Any
    delta_hat: Any
    margin: Any
    omega0: float
    eps: float
    beta_min: float

    def initial_guess(self, D: Any, Kp: Any, Kd: Any) -> np.ndarray:
        """Initial guess of :attr:`x` from numeric ``D``, ``Kp``, ``Kd`` (a warm start).

        Parameters
        ----------
        D, Kp, Kd : array_like, shape (n, n)
            Numeric values at the point the solver starts from (SI units as in
            :func:`criterion`).

        Returns
        -------
        numpy.ndarray, shape (n_x,)
            ``α̂, β̂`` slightly below their eigenvalues, ``ĝ, d̂`` at their
            Frobenius bounds, and the Cholesky factors of the slack matrices.
        """
        return _criterion_guess(D, Kp, Kd, self.omega0, self.eps, self.beta_min)


@dataclasses.dataclass(frozen=True, eq=False)
class LyapunovBlock(ConstraintBlock):
    """The exact-mode encoding of :func:`lyapunov_constraints`; a :class:`ConstraintBlock`.

    Attributes
    ----------
    P : casadi.SX or casadi.MX, shape (2n, 2n)
        The symmetric certificate matrix (in scaled descriptor coordinates).
    sigma_hat : casadi.SX or casadi.MX
        The decision variable ``σ̂ = σ/ω0`` [-].
    sigma : casadi.SX or casadi.MX
        The certified decay rate ``σ = ω0 σ̂`` [1/s] (maximise it for the best bound).
    omega0 : float
        Time scale of the non-dimensionalisation [rad/s].
    eps : float
        Cholesky diagonal bound [-].
    sigma_min : float
        Lower bound of ``σ`` [1/s].
    kappa : float
        Bound of the mean eigenvalue of ``P`` (``trace P ≤ 2n κ``, ``P ⪰ I``) [-].
    """

    P: Any
    sigma_hat: Any
    sigma: Any
    omega0: float
    eps: float
    sigma_min: float
    kappa: float

    def initial_guess(self, D: Any, Kp: Any, Kd: Any) -> np.ndarray:
        """Initial guess of :attr:`x` from numeric ``D``, ``Kp``, ``Kd`` (a warm start).

        Parameters
        ----------
        D, Kp, Kd : array_like, shape (n, n)
            Numeric values at the point the solver starts from.

        Returns
        -------
        numpy.ndarray, shape (n_x,)
            ``σ̂`` at half the exact decay rate (at least ``σ_min``), ``P`` from a
            numeric Lyapunov solve at that rate (identity if unstable), scaled to
            the normalisation, and the Cholesky factors of the slack matrices.
        """
        return _lyapunov_guess(D, Kp, Kd, self.omega0, self.eps, self.sigma_min, self.kappa)


# ---- symbolic helpers ------------------------------------------------------


def _symbol_class(*values: Any) -> type:
    """``ca.MX`` if any value is MX, else ``ca.SX``."""
    return ca.MX if any(isinstance(v, ca.MX) for v in values) else ca.SX


def _as_symbolic(owner: str, name: str, value: Any, cls: type) -> Any:
    """Convert ``value`` (SX, MX, DM or array) to a square matrix of class ``cls``."""
    if isinstance(value, _SYMBOLIC):
        out = value
    else:
        try:
            out = cls(ca.DM(np.asarray(value, dtype=float)))
        except (TypeError, ValueError, NotImplementedError, RuntimeError) as exc:
            raise ValueError(f"{owner}: {name} must be a CasADi or numeric matrix") from exc
    if out.size1() != out.size2() or out.size1() == 0:
        raise ValueError(f"{owner}: {name} must be square n x n, got {out.size1()}x{out.size2()}")
    return out


def _tril_pairs(n: int) -> list[tuple[int, int]]:
    """Lower-triangle index pairs ``(i, j)``, ``i ≥ j``, row by row."""
    return [(i, j) for i in range(n) for j in range(i + 1)]


def _tril_vector(X: Any) -> Any:
    """The lower triangle of ``X`` as a column, in :func:`_tril_pairs` order."""
    n = X.size1()
    return ca.vec(X)[[i + j * n for i, j in _tril_pairs(n)]]


def _tril_matrix(v: Any, n: int, symmetric: bool = False) -> Any:
    """Matrix from a lower-triangle vector (lower-triangular, or its symmetric fill)."""
    rows, cols = [], []
    for k, (i, j) in enumerate(_tril_pairs(n)):
        rows.append(i + j * n)
        cols.append(k)
        if symmetric and i != j:
            rows.append(j + i * n)
            cols.append(k)
    T = ca.DM.triplet(rows, cols, ca.DM.ones(len(rows)), n * n, n * (n + 1) // 2)
    return ca.reshape(ca.mtimes(T, v), n, n)


def _symbolic_cholesky(X: Any) -> list[list[Any]]:
    """Lower Cholesky factor of a symbolic SPD matrix, as nested lists of scalars."""
    n = X.size1()
    L: list[list[Any]] = [[0.0] * n for _ in range(n)]
    for j in range(n):
        s = X[j, j]
        for k in range(j):
            s = s - L[j][k] ** 2
        L[j][j] = ca.sqrt(s)
        for i in range(j + 1, n):
            s = X[i, j]
            for k in range(j):
                s = s - L[i][k] * L[j][k]
            L[i][j] = s / L[j][j]
    return L


def _symbolic_forward(L: list[list[Any]], B: Any) -> Any:
    """``L⁻¹ B`` by forward substitution with the nested-list factor ``L``."""
    rows: list[Any] = []
    for i in range(len(L)):
        r = B[i, :]
        for k in range(i):
            r = r - L[i][k] * rows[k]
        rows.append(r / L[i][i])
    return ca.vertcat(*rows)


def _symbolic_congruence(L: list[list[Any]], X: Any) -> Any:
    """``L⁻¹ X L⁻ᵀ`` with the nested-list factor ``L``."""
    Y = _symbolic_forward(L, X)
    return _symbolic_forward(L, Y.T).T


def _positive(owner: str, name: str, value: Any, unit: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{owner}: {name} must be a number {unit}, got {value!r}") from exc
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"{owner}: {name} must be finite and > 0 {unit}, got {value!r}")
    return v


def _cholesky_guess(X: np.ndarray, eps: float) -> np.ndarray:
    """Lower-triangle vector of a Cholesky factor of ``X`` (shifted to be SPD), diag ≥ eps."""
    Xs = _sym(np.asarray(X, dtype=float))
    n = Xs.shape[0]
    lam = np.linalg.eigvalsh(Xs)
    floor = max(eps**2, 1e-12 * max(1.0, float(np.max(np.abs(lam)))))
    shift = max(0.0, floor - lam[0])
    L = np.linalg.cholesky(Xs + shift * np.eye(n))
    idx = np.arange(n)
    L[idx, idx] = np.maximum(L[idx, idx], eps)
    return np.array([L[i, j] for i, j in _tril_pairs(n)])


# ---- encodings ---------------------------------------------------------------


def psd_cholesky(X: Any, name: str, eps: float = 1e-8, X0: Any = None) -> ConstraintBlock:
    """Encode ``X ⪰ 0`` as ``X = L Lᵀ`` with a lower-triangular slack ``L``.

    Parameters
    ----------
    X : casadi.SX, casadi.MX or array_like, shape (n, n)
        The matrix to constrain; only its symmetric part ``(X + Xᵀ)/2`` is used.
        It should be non-dimensional and of order one, since ``eps`` is absolute.
    name : str
        Prefix of the slack's symbol and of the variable and constraint names.
    eps : float, optional
        Lower bound of the diagonal of ``L`` [-]. Bounded away from 0, it keeps
        the factor unique and its Jacobian regular, and makes the constraint
        ``X ≻ 0`` (every Cholesky pivot of ``X`` is at least ``eps²``).
    X0 : array_like, shape (n, n), optional
        Numeric value of ``X`` at the initial point; the guess of ``L`` is its
        Cholesky factor (after a shift if needed). Default: ``L = I``.

    Returns
    -------
    ConstraintBlock
        ``n(n+1)/2`` variables (``name.L[i,j]``, ``i ≥ j``) and as many equality
        constraints ``tril((X + Xᵀ)/2 − L Lᵀ) = 0`` (``name.X-LLT[i,j]``).

    Raises
    ------
    ValueError
        If ``X`` is not square, ``name`` is empty or ``eps`` is not positive.
    """
    owner = "psd_cholesky"
    if not isinstance(name, str) or not name:
        raise ValueError(f"{owner}: name must be a non-empty string, got {name!r}")
    eps = _positive(owner, "eps", eps, "[-]")
    cls = _symbol_class(X)
    X = _as_symbolic(owner, "X", X, cls)
    n = X.size1()
    pairs = _tril_pairs(n)
    m = len(pairs)
    v = cls.sym(f"{name}.L", m)
    L = _tril_matrix(v, n)
    g = _tril_vector(0.5 * (X + X.T) - ca.mtimes(L, L.T))
    diag = np.array([i == j for i, j in pairs])
    if X0 is None:
        x0 = np.where(diag, 1.0, 0.0)
    else:
        X0 = np.asarray(X0, dtype=float)
        if X0.shape != (n, n):
            raise ValueError(f"{owner}: X0 must have shape ({n}, {n}), got {X0.shape}")
        x0 = _cholesky_guess(X0, eps)
    return ConstraintBlock(
        x=v,
        x0=x0,
        lbx=np.where(diag, eps, -np.inf),
        ubx=np.full(m, np.inf),
        g=g,
        lbg=np.zeros(m),
        ubg=np.zeros(m),
        names=tuple(f"{name}.L[{i},{j}]" for i, j in pairs),
        g_names=tuple(f"{name}.X-LLT[{i},{j}]" for i, j in pairs),
    )


def _normalised_numeric(D: Any, Kp: Any, Kd: Any, owner: str) -> tuple[np.ndarray, np.ndarray]:
    """Numeric ``L_D⁻¹ K L_D⁻ᵀ`` of ``Kp`` and ``Kd`` for one system."""
    D, Kp, Kd, batch = _systems(owner, D, Kp, Kd)
    if batch:
        raise ValueError(f"{owner}: takes one system, got batch shape {batch}")
    Linv = _inverse_factor(owner, D)
    return Linv @ Kp @ Linv.T, Linv @ Kd @ Linv.T


def _criterion_guess(
    D: Any, Kp: Any, Kd: Any, omega0: float, eps: float, beta_min: float
) -> np.ndarray:
    Np, Nq = _normalised_numeric(D, Kp, Kd, "CriterionBlock.initial_guess")
    Np, Nq = Np / omega0**2, Nq / omega0
    n = Np.shape[0]
    lam_p = np.linalg.eigvalsh(_sym(Np))
    alpha = float(lam_p[0]) - (1e-3 * float(np.max(np.abs(lam_p))) + eps)
    beta = max(float(np.linalg.eigvalsh(_sym(Nq))[0]) * (1 - 1e-3), beta_min)
    g = math.sqrt(0.5 * float(np.sum(_skew(Np) ** 2))) / beta
    d = math.sqrt(0.5 * float(np.sum(_skew(Nq) ** 2))) / beta
    slack_alpha = _cholesky_guess(_sym(Np) - alpha * np.eye(n), eps)
    slack_beta = _cholesky_guess(_sym(Nq) / beta - np.eye(n), eps)
    return np.concatenate([[alpha, beta, g, d], slack_alpha, slack_beta])


def criterion_constraints(
    D: Any,
    Kp: Any,
    Kd: Any,
    omega0: float,
    margin_min: Any = 0.0,
    eps: float = 1e-8,
    *,
    name: str = "criterion",
    beta_min: float = 1e-8,
    initial: tuple[Any, Any, Any] | None = None,
) -> CriterionBlock:
    r"""Smooth, non-dimensional NLP encoding of the stability criterion (MODEL.md §6).

    Parameters
    ----------
    D : casadi.SX, casadi.MX or array_like, shape (n, n)
        Inertia matrix [kg, kg·m²], an expression of other decision variables or
        parameters; must stay symmetric positive definite (its symbolic Cholesky
        factor is used).
    Kp : casadi.SX, casadi.MX or array_like, shape (n, n)
        Stiffness matrix [N/m, N·m/rad].
    Kd : casadi.SX, casadi.MX or array_like, shape (n, n)
        Damping matrix [N·s/m, N·m·s/rad].
    omega0 : float
        Time scale [rad/s]: ``P = Kp/ω0²`` and ``Q = Kd/ω0`` are non-dimensional.
        Choose it near ``√(mass-normalised stiffness)`` so that ``α̂ ≈ 1``.
    margin_min : float or casadi expression, optional
        Least margin ``m`` to enforce, in ``[0, 1)`` when a number [-]. May be a
        parameter or a decision variable (e.g. maximised).
    eps : float, optional
        Diagonal bound of the Cholesky slacks and strictness of the scalar
        inequality [-].
    name : str, optional
        Prefix of every variable and constraint name.
    beta_min : float, optional
        Lower bound of ``β̂`` [-], which keeps the division by ``β̂`` smooth.
    initial : tuple of array_like, optional
        Numeric ``(D, Kp, Kd)`` at the initial point, used for
        :attr:`~ConstraintBlock.x0` (see :meth:`CriterionBlock.initial_guess`).
        Default: ``α̂ = 0``, ``β̂ = max(1, β_min)``, ``ĝ = d̂ = 0``, slacks ``L = I``.

    Returns
    -------
    CriterionBlock
        Variables ``[α̂, β̂, ĝ, d̂, L_α, L_β]`` (each slack ``n(n+1)/2`` entries)
        and constraints ``[‖N_P,as‖_F²/(2β̂²) − ĝ² ≤ 0, ‖N_Q,as‖_F²/(2β̂²) − d̂² ≤ 0,
        c ≥ ε, tril(N_P,s − α̂I − L_α L_αᵀ) = 0, tril(N_Q,s/β̂ − I − L_β L_βᵀ) = 0]``.

    Raises
    ------
    ValueError
        On non-square or mismatched matrices, a non-positive ``omega0``, ``eps``
        or ``beta_min``, or a numeric ``margin_min`` outside ``[0, 1)``.

    Notes
    -----
    With :math:`D = L_D L_D^T` (a symbolic Cholesky factor), the normalised
    non-dimensional matrices :math:`N_P = L_D^{-1} P L_D^{-T}` and
    :math:`N_Q = L_D^{-1} Q L_D^{-T}`, and the decision variables
    :math:`\hat\alpha`, :math:`\hat\beta`, :math:`\hat g = \hat\gamma/\hat\beta`,
    :math:`\hat d = \hat\delta/\hat\beta`, the constraints are

    .. math::

        N_{P,s} - \hat\alpha I \succeq 0, \qquad
        N_{Q,s}/\hat\beta - I \succeq 0, \qquad
        \frac{\|N_{P,as}\|_F^2}{2\hat\beta^2} \le \hat g^2, \qquad
        \frac{\|N_{Q,as}\|_F^2}{2\hat\beta^2} \le \hat d^2,

    .. math::

        c = (1 - m_{\min})\,\hat\alpha - \hat g\,\hat\delta - \hat g^2 \ge \varepsilon,
        \qquad \hat\delta = \hat\beta \hat d, \quad \hat\beta \ge \beta_{\min} > 0.

    With :math:`m_{\min} = 0`, ``c`` is MODEL.md's divided inequality
    :math:`\hat\alpha - \hat g\hat\delta - \hat g^2 \ge \varepsilon` (the criterion
    :math:`\hat\alpha\hat\beta^2 - \hat\beta\hat\gamma\hat\delta - \hat\gamma^2`
    divided by :math:`\hat\beta^2`); otherwise it is :math:`m \ge m_{\min} + \varepsilon/\hat\alpha`
    for the margin :math:`m = 1 - (\hat g^2 + \hat g\hat\delta)/\hat\alpha`, which is
    invariant under the time scaling. Every feasible point certifies the system:
    :math:`\alpha \ge \hat\alpha\omega_0^2`, :math:`\beta \ge \hat\beta\omega_0`,
    :math:`\gamma \le \hat g\hat\beta\omega_0^2`, :math:`\delta \le \hat d\hat\beta\omega_0`.

    Scaling. The PSD constraints are congruent (by :math:`L_D`) to MODEL.md's
    :math:`P_s - \hat\alpha D \succeq 0` and :math:`Q_s - \hat\beta D \succeq 0`,
    but their slacks are of the order of the normalised eigenvalues whatever
    the units of ``D``. Mass-normalised stiffness (~ :math:`\omega_0^2`) and
    damping can differ by many decades, so :math:`\hat\beta`, :math:`\hat\gamma`
    and :math:`\hat\delta` can be ~1e-5 while :math:`\hat\alpha \approx 1`: every
    damping-side row is therefore divided by :math:`\hat\beta` (or
    :math:`\hat\beta^2`), which makes the whole encoding invariant under a
    scaling of ``Kd`` and keeps every row of order one; the squared skew bounds
    would otherwise be ~1e-10 and vanish below IPOPT's tolerances. The
    Frobenius bounds use :math:`\|S\|_2 \le \|S\|_F/\sqrt2` for skew :math:`S`,
    exact for :math:`n \le 3` and conservative above.
    """
    owner = "criterion_constraints"
    omega0 = _positive(owner, "omega0", omega0, "[rad/s]")
    eps = _positive(owner, "eps", eps, "[-]")
    beta_min = _positive(owner, "beta_min", beta_min, "[-]")
    if not isinstance(name, str) or not name:
        raise ValueError(f"{owner}: name must be a non-empty string, got {name!r}")
    if not isinstance(margin_min, _SYMBOLIC):
        m = float(margin_min)
        if not (0.0 <= m < 1.0):
            raise ValueError(f"{owner}: margin_min must be in [0, 1) [-], got {margin_min!r}")
        margin_min = m
    cls = _symbol_class(D, Kp, Kd, margin_min)
    D, Kp, Kd = _square_triple(owner, D, Kp, Kd, cls)
    n = D.size1()

    # ---- normalised, non-dimensional matrices ----
    L_D = _symbolic_cholesky(0.5 * (D + D.T))
    Np = _symbolic_congruence(L_D, Kp / omega0**2)  # L_D⁻¹ P L_D⁻ᵀ
    Nq = _symbolic_congruence(L_D, Kd / omega0)  # L_D⁻¹ Q L_D⁻ᵀ

    # ---- decision variables ----
    alpha_hat = cls.sym(f"{name}.alpha_hat")  # ≤ λmin(N_P,s)
    beta_hat = cls.sym(f"{name}.beta_hat")  # ≤ λmin(N_Q,s)
    g_hat = cls.sym(f"{name}.g_hat")  # ≥ ‖N_P,as‖₂/β̂
    d_hat = cls.sym(f"{name}.d_hat")  # ≥ ‖N_Q,as‖₂/β̂
    eye = cls.eye(n)
    slack_alpha = psd_cholesky(0.5 * (Np + Np.T) - alpha_hat * eye, f"{name}.alpha", eps)
    slack_beta = psd_cholesky(0.5 * (Nq + Nq.T) / beta_hat - eye, f"{name}.beta", eps)

    # ---- constraints ----
    delta_hat = d_hat * beta_hat
    g_gamma = 0.5 * ca.sumsqr(0.5 * (Np - Np.T) / beta_hat) - g_hat**2  # ≤ 0
    g_delta = 0.5 * ca.sumsqr(0.5 * (Nq - Nq.T) / beta_hat) - d_hat**2  # ≤ 0
    g_crit = (1 - margin_min) * alpha_hat - g_hat * delta_hat - g_hat**2  # ≥ ε

    scalars = ConstraintBlock(
        x=ca.vertcat(alpha_hat, beta_hat, g_hat, d_hat),
        x0=np.array([0.0, max(1.0, beta_min), 0.0, 0.0]),
        lbx=np.array([0.0, beta_min, 0.0, 0.0]),
        ubx=np.full(4, np.inf),
        g=ca.vertcat(g_gamma, g_delta, g_crit),
        lbg=np.array([-np.inf, -np.inf, eps]),
        ubg=np.array([0.0, 0.0, np.inf]),
        names=tuple(f"{name}.{s}" for s in ("alpha_hat", "beta_hat", "g_hat", "d_hat")),
        g_names=tuple(f"{name}.{s}" for s in ("gamma_bound", "delta_bound", "criterion")),
    )
    base = ConstraintBlock.concat(scalars, slack_alpha, slack_beta)
    block = CriterionBlock(
        **_fields(base),
        alpha_hat=alpha_hat,
        beta_hat=beta_hat,
        g_hat=g_hat,
        d_hat=d_hat,
        gamma_hat=g_hat * beta_hat,
        delta_hat=delta_hat,
        margin=1 - (g_hat**2 + g_hat * delta_hat) / alpha_hat,
        omega0=omega0,
        eps=eps,
        beta_min=beta_min,
    )
    if initial is not None:
        block = dataclasses.replace(block, x0=block.initial_guess(*initial))
    return block


def _fields(block: ConstraintBlock) -> dict[str, Any]:
    """The :class:`ConstraintBlock` fields of ``block`` (shallow, for subclassing)."""
    return {f.name: getattr(block, f.name) for f in dataclasses.fields(ConstraintBlock)}


def _square_triple(owner: str, D: Any, Kp: Any, Kd: Any, cls: type) -> tuple[Any, Any, Any]:
    """Convert ``D, Kp, Kd`` to ``cls`` matrices and check they are all n×n."""
    D = _as_symbolic(owner, "D", D, cls)
    Kp = _as_symbolic(owner, "Kp", Kp, cls)
    Kd = _as_symbolic(owner, "Kd", Kd, cls)
    n = D.size1()
    for label, K in (("Kp", Kp), ("Kd", Kd)):
        if K.size1() != n:
            raise ValueError(
                f"{owner}: {label} must be {n}x{n} like D, got {K.size1()}x{K.size2()}"
            )
    return D, Kp, Kd


def _descriptor_numeric(
    D: Any, Kp: Any, Kd: Any, omega0: float, owner: str
) -> tuple[np.ndarray, np.ndarray]:
    """Numeric ``E = blkdiag(I, D)`` and ``Ã = [[0, I], [−Kp/ω0², −Kd/ω0]]``."""
    D, Kp, Kd, batch = _systems(owner, D, Kp, Kd)
    if batch:
        raise ValueError(f"{owner}: takes one system, got batch shape {batch}")
    _cholesky(owner, D)
    n = D.shape[0]
    E = scipy.linalg.block_diag(np.eye(n), D)
    At = np.block([[np.zeros((n, n)), np.eye(n)], [-Kp / omega0**2, -Kd / omega0]])
    return E, At


def _lyapunov_m(E: np.ndarray, At: np.ndarray, P: np.ndarray, s: float) -> np.ndarray:
    """Numeric ``M = −(ÃᵀPE + EᵀPÃ + 2σ̂ EᵀPE)``."""
    return -(At.T @ P @ E + E.T @ P @ At + 2.0 * s * E.T @ P @ E)


def _lyapunov_guess(
    D: Any, Kp: Any, Kd: Any, omega0: float, eps: float, sigma_min: float, kappa: float
) -> np.ndarray:
    owner = "LyapunovBlock.initial_guess"
    E, At = _descriptor_numeric(D, Kp, Kd, omega0, owner)
    N = E.shape[0]
    A = np.linalg.solve(E, At)  # E⁻¹Ã, the scaled state matrix
    rate = -float(np.max(np.linalg.eigvals(A).real))
    s_min = sigma_min / omega0
    s = max(s_min, 0.5 * rate) if rate > 0 else s_min
    W = scipy.linalg.solve_continuous_lyapunov((A + s * np.eye(N)).T, -np.eye(N))
    W = _sym(W)
    if not (np.all(np.isfinite(W)) and np.linalg.eigvalsh(W)[0] > 0):
        W = E.T @ E
    Einv = np.linalg.inv(E)
    P = _sym(Einv.T @ W @ Einv)  # EᵀPE = W
    lam_min, trace = float(np.linalg.eigvalsh(P)[0]), float(np.trace(P))
    P *= min(1.5 / lam_min, 0.9 * kappa * N / trace)  # inside I ⪯ P, trace P ≤ κN
    p = np.array([P[i, j] for i, j in _tril_pairs(N)])
    slack_P = _cholesky_guess(P - np.eye(N), eps)
    return np.concatenate([[s], p, slack_P, _cholesky_guess(_lyapunov_m(E, At, P, s), eps)])


def lyapunov_constraints(
    D: Any,
    Kp: Any,
    Kd: Any,
    omega0: float,
    sigma_min: float = 0.0,
    eps: float = 1e-8,
    *,
    kappa: float = 100.0,
    name: str = "lyapunov",
    initial: tuple[Any, Any, Any] | None = None,
) -> LyapunovBlock:
    r"""Exact-mode NLP encoding: a Lyapunov certificate of the decay rate ``σ``.

    Parameters
    ----------
    D : casadi.SX, casadi.MX or array_like, shape (n, n)
        Inertia matrix [kg, kg·m²] (an expression of other variables or parameters).
    Kp : casadi.SX, casadi.MX or array_like, shape (n, n)
        Stiffness matrix [N/m, N·m/rad].
    Kd : casadi.SX, casadi.MX or array_like, shape (n, n)
        Damping matrix [N·s/m, N·m·s/rad].
    omega0 : float
        Time scale [rad/s] of the non-dimensionalisation ``τ = ω0 t``.
    sigma_min : float, optional
        Least decay rate to certify [1/s] (bound of ``σ = ω0 σ̂``).
    eps : float, optional
        Diagonal bound of the Cholesky slacks [-].
    kappa : float, optional
        Bound of the mean eigenvalue of ``P``: ``trace P ≤ 2n κ`` with ``P ⪰ I``,
        so ``cond(P) ≤ 2n κ`` [-]. Raise it for strongly non-normal systems whose
        certificates are ill-conditioned.
    name : str, optional
        Prefix of every variable and constraint name.
    initial : tuple of array_like, optional
        Numeric ``(D, Kp, Kd)`` at the initial point; used for the initial guess
        (see :meth:`LyapunovBlock.initial_guess`). Default: ``σ̂ = σ_min/ω0``,
        ``P = 2I``, slacks ``L = I``.

    Returns
    -------
    LyapunovBlock
        Variables ``[σ̂, tril(P) (N(N+1)/2), L_P, L_M]`` with ``N = 2n``, and
        constraints ``[trace P ≤ 2nκ, tril(P − I − L_P L_Pᵀ) = 0, tril(M − L_M L_Mᵀ) = 0]``.

    Raises
    ------
    ValueError
        On non-square or mismatched matrices, a non-positive ``omega0`` or
        ``eps``, or a non-finite ``sigma_min``.

    Notes
    -----
    In the scaled time :math:`\tau = \omega_0 t` and state
    :math:`x = (q, \dot q/\omega_0)` the dynamics are in descriptor form
    :math:`E\,x' = \tilde A\,x` with

    .. math::

        E = \begin{bmatrix} I & 0 \\ 0 & D \end{bmatrix}, \qquad
        \tilde A = \begin{bmatrix} 0 & I \\ -K_p/\omega_0^2 & -K_d/\omega_0 \end{bmatrix},

    so no inverse of ``D`` appears. With :math:`V = x^T E^T P E x` the constraints

    .. math::

        P = P^T \succeq I, \qquad
        M = -\left(\tilde A^T P E + E^T P \tilde A + 2\hat\sigma\, E^T P E\right) \succeq 0,
        \qquad \operatorname{tr} P \le 2n\kappa, \qquad \hat\sigma \ge \sigma_{\min}/\omega_0,

    give :math:`V' \le -2\hat\sigma V`: every eigenvalue of the state matrix has
    real part at most :math:`-\sigma = -\omega_0\hat\sigma`. Both semidefinite
    constraints are Cholesky slacks (:func:`psd_cholesky`). ``P ⪰ I`` removes
    the homogeneity in ``P`` and, unlike ``trace P = 2n`` with ``P ≻ 0``, keeps
    ``P`` uniformly definite, so a slightly violated ``M ⪰ 0`` cannot certify a
    slow mode through a nearly singular ``P`` (with the trace normalisation
    IPOPT does find such false certificates). The trace cap makes the feasible
    set of ``P`` compact; without it the barrier on the slacks lets ``P`` grow
    and IPOPT crawls. For a certificate with ``cond(P) ≤ 2nκ`` the condition is
    necessary and sufficient: the largest feasible ``σ`` approaches the exact
    decay rate from below (the slack bound ``eps`` keeps it slightly below).
    Maximising ``σ`` makes ``M`` singular at the optimum, which makes IPOPT
    slower (tens to hundreds of iterations) than a fixed ``σ ≥ σ_min``.
    """
    owner = "lyapunov_constraints"
    omega0 = _positive(owner, "omega0", omega0, "[rad/s]")
    eps = _positive(owner, "eps", eps, "[-]")
    kappa = _positive(owner, "kappa", kappa, "[-]")
    if kappa <= 1.0:
        raise ValueError(f"{owner}: kappa must be > 1 [-] (P ⪰ I needs trace P ≥ 2n), got {kappa}")
    try:
        sigma_min = float(sigma_min)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{owner}: sigma_min must be a number [1/s], got {sigma_min!r}") from exc
    if not math.isfinite(sigma_min):
        raise ValueError(f"{owner}: sigma_min must be finite [1/s], got {sigma_min}")
    if not isinstance(name, str) or not name:
        raise ValueError(f"{owner}: name must be a non-empty string, got {name!r}")
    cls = _symbol_class(D, Kp, Kd)
    D, Kp, Kd = _square_triple(owner, D, Kp, Kd, cls)
    n = D.size1()
    N = 2 * n

    # ---- descriptor form in scaled time ----
    eye_n = cls.eye(n)
    zero_n = cls(n, n)
    E = ca.blockcat([[eye_n, zero_n], [zero_n, 0.5 * (D + D.T)]])
    At = ca.blockcat([[zero_n, eye_n], [-Kp / omega0**2, -Kd / omega0]])

    # ---- decision variables ----
    sigma_hat = cls.sym(f"{name}.sigma_hat")
    pairs = _tril_pairs(N)
    p = cls.sym(f"{name}.P", len(pairs))
    P = _tril_matrix(p, N, symmetric=True)
    PE = ca.mtimes(P, E)
    M = -(ca.mtimes(At.T, PE) + ca.mtimes(PE.T, At) + 2 * sigma_hat * ca.mtimes(E.T, PE))
    slack_P = psd_cholesky(P - cls.eye(N), f"{name}.P", eps)
    slack_M = psd_cholesky(M, f"{name}.M", eps)

    # ---- constraints ----
    diag = np.array([i == j for i, j in pairs])
    own = ConstraintBlock(
        x=ca.vertcat(sigma_hat, p),
        x0=np.concatenate([[sigma_min / omega0], np.where(diag, 2.0, 0.0)]),
        lbx=np.concatenate([[sigma_min / omega0], np.full(len(pairs), -np.inf)]),
        ubx=np.full(len(pairs) + 1, np.inf),
        g=ca.trace(P),  # ≤ 2nκ: a compact set of certificates
        lbg=np.array([float(N)]),
        ubg=np.array([kappa * N]),
        names=(f"{name}.sigma_hat", *(f"{name}.P[{i},{j}]" for i, j in pairs)),
        g_names=(f"{name}.trace",),
    )
    base = ConstraintBlock.concat(own, slack_P, slack_M)
    block = LyapunovBlock(
        **_fields(base),
        P=P,
        sigma_hat=sigma_hat,
        sigma=omega0 * sigma_hat,
        omega0=omega0,
        eps=eps,
        sigma_min=sigma_min,
        kappa=kappa,
    )
    if initial is not None:
        block = dataclasses.replace(block, x0=block.initial_guess(*initial))
    return block
