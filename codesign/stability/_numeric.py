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

from codesign.errors import ModelError

__all__ = [
    "Criterion",
    "LyapunovCertificate",
    "StabilityVerdict",
    "criterion",
    "decay_rate",
    "lyapunov_certificate",
    "stability_verdict",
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
        raise ModelError(f"{owner}: {name} must be a real array, got {value!r}") from exc
    if arr.ndim < 2 or arr.shape[-1] != arr.shape[-2] or arr.shape[-1] == 0:
        raise ModelError(
            f"{owner}: {name} must have shape (..., n, n) with n >= 1, got shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise ModelError(f"{owner}: {name} must be finite, got non-finite entries")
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
            raise ModelError(
                f"{owner}: {name} must be {n}x{n} like D, got shape {arr.shape} (D: {D.shape})"
            )
    try:
        batch = np.broadcast_shapes(D.shape[:-2], Kp.shape[:-2], Kd.shape[:-2])
    except ValueError as exc:
        raise ModelError(
            f"{owner}: leading axes of D {D.shape}, Kp {Kp.shape}, Kd {Kd.shape} do not broadcast"
        ) from exc
    return D, Kp, Kd, batch


def _cholesky(owner: str, D: np.ndarray) -> np.ndarray:
    """Batched lower Cholesky factor of ``D``; ``ModelError`` unless every ``D`` is SPD."""
    scale = np.max(np.abs(D), axis=(-2, -1))
    asym = np.max(np.abs(D - np.swapaxes(D, -1, -2)), axis=(-2, -1))
    bad = asym > _SYMMETRY_RTOL * scale
    if np.any(bad):
        index = tuple(int(i) for i in np.argwhere(bad)[0]) if bad.ndim else ()
        raise ModelError(
            f"{owner}: D must be symmetric, got |D - D^T| = {float(asym[index]):.3g} "
            f"at batch index {index} (max |D| = {float(scale[index]):.3g})"
        )
    try:
        return np.linalg.cholesky(D)
    except np.linalg.LinAlgError:
        lam = np.linalg.eigvalsh(D)[..., 0]
        index = tuple(int(i) for i in np.argwhere(lam <= 0)[0]) if lam.ndim else ()
        raise ModelError(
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
# rounding bounds
# ---------------------------------------------------------------------------

_U = float(np.finfo(float).eps) / 2.0
"""Unit roundoff ``u = 2⁻⁵³`` of IEEE double precision [-]."""

_MARGIN_FLOOR = 16.0 * _U
"""Least worst-case margin that certifies: covers the rounding of the margin formula [-]."""

_PHI_MAX = 0.5
"""Largest ``‖L̂⁻¹ D L̂⁻ᵀ − I‖`` for which the normalisation is trusted [-]."""


def _product_bound(k: int) -> float:
    """Constant ``c`` with ``|fl(XYZ) − XYZ| ≤ c·|X||Y||Z|`` for inner size ``k``.

    Each of the two products has ``|fl(XY) − XY| ≤ γ_k |X||Y|``,
    ``γ_k = ku/(1 − ku)`` (Higham, *Accuracy and Stability of Numerical
    Algorithms*, 2nd ed., §3.5), together ``γ_{2k}``; one more ``u`` covers the
    rounded symmetric/skew split of the middle factor (or an added term). The
    factor 2 over ``(2k + 2)u`` absorbs ``γ``'s denominator and the rounding of
    the bound's own evaluation (``|X|``, its products, the Frobenius norm).
    """
    return 2.0 * (2 * k + 2) * _U


def _eig_bound(k: int) -> float:
    """Backward error ``p(k)·u`` assumed of LAPACK's symmetric eigensolver and SVD.

    Both are backward stable: the computed eigen/singular values are exact for a
    matrix within ``p(k)·u·‖X‖₂`` of the input. LAPACK states ``p`` as "a modestly
    growing function"; ``p(k) = 4k²`` is above the a-priori bound of Householder
    tridiagonalisation/bidiagonalisation, which grows like ``k²`` at worst.
    """
    return 4.0 * k * k * _U


def _fro(X: np.ndarray) -> np.ndarray:
    """Batched Frobenius norm over the last two axes (an upper bound of ``‖X‖₂``)."""
    if np.iscomplexobj(X):
        X = np.abs(X)
    return np.sqrt(np.sum(X * X, axis=(-2, -1)))


def _finite_or_inf(x: np.ndarray) -> np.ndarray:
    """``x`` with every non-finite entry replaced by ``+inf`` (an unusable bound)."""
    return np.where(np.isfinite(x), x, np.inf)


def _normaliser(owner: str, D: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``T = L̂⁻¹`` (computed) and a rigorous bound ``φ ≥ ‖T D Tᵀ − I‖₂``.

    ``T`` is whatever float matrix the substitution returns; ``φ`` is measured a
    posteriori, so neither the Cholesky factor nor its inverse need be accurate:
    ``φ = ‖fl(T D Tᵀ) − I‖_F + c·‖|T||D||T|ᵀ‖_F`` with ``c`` of
    :func:`_product_bound`.
    """
    T = _inverse_factor(owner, D)
    TT = np.swapaxes(T, -1, -2)
    absT = np.abs(T)
    n = D.shape[-1]
    spread = absT @ np.abs(D) @ np.swapaxes(absT, -1, -2)
    phi = _fro(T @ D @ TT - np.eye(n)) + _product_bound(n) * _fro(spread)
    return T, _finite_or_inf(phi)


def _relative_factor(phi: np.ndarray) -> np.ndarray:
    """``φ/(1 − φ)``: the relative change a congruence with ``B = I + O(φ)`` can make."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(phi < _PHI_MAX, phi / (1.0 - phi), np.inf)


def _worst_margin(alpha: Any, beta: Any, gamma: Any, delta: Any) -> np.ndarray:
    """``1 − q(q + δ)/α`` with ``q = γ/β`` where ``α, β > 0``, else ``-inf``.

    It equals ``1 − (γ² + βγδ)/(αβ²)`` and is increasing in ``α`` and ``β`` and
    decreasing in ``γ, δ ≥ 0``; the quotient form keeps ``β²`` out of the
    arithmetic (no underflow of ``αβ²`` for stiff systems with small damping).
    """
    positive = (alpha > 0) & (beta > 0)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        q = np.where(gamma == 0, 0.0, gamma / beta)
        ratio = np.where(q == 0, 0.0, q * (q + delta) / alpha)
    return np.where(positive, 1.0 - ratio, -np.inf)


# ---------------------------------------------------------------------------
# criterion
# ---------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Criterion:
    """Mass-normalised criterion quantities of one system or a batch of systems.

    Each field is a float, bool or str (one system) or an array of the batch
    shape. The four quantities are the float64 values; each comes with a
    rigorous bound of its rounding error (see :func:`criterion`), and the verdict
    holds for every system consistent with those bounds.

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
        ``1 − (γ² + βγδ)/(αβ²)`` of the float values when ``α, β > 0``, else
        ``-inf`` [-]. It is 1 for a symmetric system; its sign is that of the
        criterion only where the rounding bounds resolve it (see ``verdict``).
    certified : bool or numpy.ndarray
        ``verdict == "certified"``: the criterion holds for the exact ``α, β, γ, δ``
        of the given matrices despite rounding, so the system is asymptotically
        stable (sufficient, not necessary).
    verdict : str or numpy.ndarray of str
        ``"certified"`` if ``margin_lower > 0`` (by more than the rounding of the
        margin formula); ``"not certified"`` if the criterion fails for every
        value inside the bounds (``α + e_α ≤ 0``, ``β + e_β ≤ 0`` or
        ``margin_upper < 0``); ``"indeterminate"`` if float64 cannot tell, i.e.
        the bounds straddle the boundary. "Not certified" says nothing about
        instability: the criterion is only sufficient.
    margin_lower, margin_upper : float or numpy.ndarray
        Bounds of the exact margin: the margin at ``(α − e_α, β − e_β, γ + e_γ,
        δ + e_δ)`` and at ``(α + e_α, β + e_β, max(γ − e_γ, 0), max(δ − e_δ, 0))``,
        ``-inf`` where the ``α`` or ``β`` of that corner is not positive [-].
    alpha_error, beta_error, gamma_error, delta_error : float or numpy.ndarray
        Rigorous bounds ``e`` of the rounding errors, ``|α_exact − alpha| ≤
        alpha_error`` etc. (``inf`` when the normalisation itself is not
        trustworthy, i.e. ``D`` is singular to working precision) [1/s², 1/s].
    """

    alpha: Any
    beta: Any
    gamma: Any
    delta: Any
    margin: Any
    certified: Any
    verdict: Any
    margin_lower: Any
    margin_upper: Any
    alpha_error: Any
    beta_error: Any
    gamma_error: Any
    delta_error: Any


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
    r"""Evaluate the stability criterion of MODEL.md §6 (vectorised), sound in float64.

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
        ``alpha``, ``beta``, ``gamma``, ``delta``, ``margin``, ``certified``, the
        ``verdict`` ("certified", "indeterminate" or "not certified"), the margin's
        bounds and the four rounding-error bounds; floats (``verdict`` a str) for
        a single system, arrays of the broadcast batch shape otherwise.

    Raises
    ------
    ModelError
        If the shapes do not match, an entry is not finite, or some ``D`` is not
        symmetric positive definite.

    Notes
    -----
    **Criterion.** With :math:`X_s = (X + X^T)/2`, :math:`X_{as} = (X - X^T)/2`
    and the mass normalisation :math:`\hat X = D^{-1/2} X D^{-1/2}`,

    .. math::

        \alpha = \lambda_{\min}(\hat K_{p,s}), \quad
        \beta = \lambda_{\min}(\hat K_{d,s}), \quad
        \gamma = \|\hat K_{p,as}\|_2, \quad
        \delta = \|\hat K_{d,as}\|_2,

    and the system is asymptotically stable if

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

    **Evaluation.** The normalisation uses the computed inverse Cholesky factor
    :math:`T = \mathrm{fl}(L^{-1})`, :math:`D = L L^T`, instead of the square root;
    all matrices are batched numpy (Cholesky, substitution, ``eigvalsh``), no loop
    runs over systems. For :math:`n \le 3` the skew norms are
    :math:`\|S\|_F/\sqrt2` exactly (one pair :math:`\pm i\sigma`); above,
    :math:`\|S\|_2^2 = \lambda_{\max}(S^T S)`.

    **Rounding.** Float64 cannot resolve, say, :math:`\alpha \approx -10^{-9}`
    next to :math:`\|\hat K_p\| \approx 10^8`, so each quantity carries a rigorous
    error bound and the verdict is taken over the whole box of values they allow.
    :math:`T` is any nonsingular float matrix, so the congruence is exact:
    with :math:`B = T D T^T`, :math:`M = T K_{p,s} T^T` and :math:`N = T K_{p,as} T^T`,
    :math:`\alpha` is the least eigenvalue of the pencil :math:`(M, B)`, i.e. of
    :math:`B^{-1/2} M B^{-1/2}`, and
    :math:`\gamma = \|B^{-1/2} N B^{-1/2}\|_2` (because :math:`B^{-1/2} T D^{1/2}`
    is orthogonal). With :math:`\varphi \ge \|B - I\|_2`, measured a posteriori as
    :math:`\|\mathrm{fl}(B) - I\|_F + c_n \| |T| |D| |T|^T \|_F`, Ostrowski's
    theorem gives :math:`\alpha = \theta\,\lambda_{\min}(M)` with
    :math:`\theta \in [1/(1+\varphi),\, 1/(1-\varphi)]` (the same factor range
    holds for :math:`\gamma/\|N\|_2`): the sign of :math:`\alpha` is that of
    :math:`\lambda_{\min}(M)`. The products :math:`\hat M = \mathrm{fl}(T X T^T)`
    of the rounded split :math:`X` satisfy (Higham §3.5)

    .. math::

        |\hat M - M| \le c_n\, |T|\,|X|\,|T|^T, \qquad c_n = 2(2n + 2)u,
        \quad u = 2^{-53},

    and ``eigvalsh`` is backward stable with error :math:`p_n u \|\hat M\|_2`,
    :math:`p_n = 4n^2`. Hence, by Weyl's theorem,

    .. math::

        |\alpha - \hat\alpha| \le e_\alpha =
            \epsilon + \frac{\varphi}{1 - \varphi}\,(|\hat\alpha| + \epsilon),
        \qquad
        \epsilon = c_n \| |T|\,|K_{p,s}|\,|T|^T \|_F + p_n u \|\hat M\|_F,

    and likewise :math:`e_\beta`; for the skew norms :math:`\epsilon` is
    :math:`c_n \| |T||K_{p,as}||T|^T \|_F` plus the error of the computed norm,
    :math:`e_{sq}/\hat\gamma` with :math:`e_{sq} = 2(n + p_n) u \|\hat N\|_F^2`
    bounding the error of :math:`\hat\gamma^2` (:math:`\sqrt{e_{sq}}` if
    :math:`\hat\gamma = 0`). The bound is of order :math:`n^2 u\,\kappa` times the
    size of the normalised matrices, with :math:`\kappa` set by
    :math:`|T||X||T|^T` against :math:`T X T^T` (it grows with the conditioning of
    ``D``), and it is exactly 0 for a zero skew part. A system with
    :math:`\varphi \ge 1/2` (``D`` singular to working precision) gets infinite
    bounds. "Exact" refers to the given float matrices; a ``D`` asymmetric within
    the tolerated rounding enters through its symmetric part (the bound on
    :math:`\|B - I\|` covers that part too).

    The margin is increasing in :math:`\alpha, \beta` and decreasing in
    :math:`\gamma, \delta \ge 0`, so the exact margin lies between its values at
    the corners :math:`(\hat\alpha - e_\alpha, \hat\beta - e_\beta,
    \hat\gamma + e_\gamma, \hat\delta + e_\delta)` (``margin_lower``) and
    :math:`(\hat\alpha + e_\alpha, \hat\beta + e_\beta, (\hat\gamma - e_\gamma)_+,
    (\hat\delta - e_\delta)_+)` (``margin_upper``). ``certified`` needs
    ``margin_lower`` :math:`> 16u` (the corners' own rounding); "not certified"
    needs ``margin_upper`` :math:`< -16u` or a non-positive corner
    :math:`\alpha` or :math:`\beta`. The extra cost over the plain evaluation is
    six small batched products and a few norms (about a third more time).
    """
    D, Kp, Kd, batch = _systems("criterion", D, Kp, Kd)
    parts = _threaded("criterion", _criterion_parts, (D, Kp, Kd), batch, workers)
    alpha, beta, gamma, delta, e_alpha, e_beta, e_gamma, e_delta = parts
    positive = (alpha > 0) & (beta > 0)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        ratio = (gamma**2 + beta * gamma * delta) / (alpha * beta**2)
        margin = np.where(positive, 1.0 - ratio, -np.inf)
        lower = _worst_margin(alpha - e_alpha, beta - e_beta, gamma + e_gamma, delta + e_delta)
        upper = _worst_margin(
            alpha + e_alpha,
            beta + e_beta,
            np.maximum(gamma - e_gamma, 0.0),
            np.maximum(delta - e_delta, 0.0),
        )
    certified = lower > _MARGIN_FLOOR
    refused = (alpha + e_alpha <= 0) | (beta + e_beta <= 0) | (upper < -_MARGIN_FLOOR)
    verdict = np.where(certified, "certified", np.where(refused, "not certified", "indeterminate"))
    return Criterion(
        alpha=_scalar_or_array(alpha),
        beta=_scalar_or_array(beta),
        gamma=_scalar_or_array(gamma),
        delta=_scalar_or_array(delta),
        margin=_scalar_or_array(margin),
        certified=_scalar_or_array(certified),
        verdict=_scalar_or_array(verdict),
        margin_lower=_scalar_or_array(lower),
        margin_upper=_scalar_or_array(upper),
        alpha_error=_scalar_or_array(e_alpha),
        beta_error=_scalar_or_array(e_beta),
        gamma_error=_scalar_or_array(e_gamma),
        delta_error=_scalar_or_array(e_delta),
    )


def _criterion_parts(D: np.ndarray, Kp: np.ndarray, Kd: np.ndarray) -> tuple[np.ndarray, ...]:
    """``(α, β, γ, δ)`` of validated stacks and their rounding bounds ``(e_α, …, e_δ)``.

    The vectorised core of :func:`criterion`; the bounds are derived there.
    """
    n = D.shape[-1]
    T, phi = _normaliser("criterion", D)
    TT, absT = np.swapaxes(T, -1, -2), np.abs(T)
    # split first, so that a zero skew part stays exactly zero after normalising
    # (and its bound is exactly 0); eigvalsh reads only the lower triangle, and
    # the elementwise bound holds for every entry, so that is covered too
    split = np.stack(np.broadcast_arrays(_sym(Kp), _sym(Kd), _skew(Kp), _skew(Kd)))
    normed = T @ split @ TT
    spread = _fro(absT @ np.abs(split) @ np.swapaxes(absT, -1, -2))
    size = _fro(normed)
    product = _product_bound(n) * spread  # ‖M̂ − M‖₂ of the four normalised matrices
    lam = np.linalg.eigvalsh(normed[:2])[..., 0]
    err_lam = product[:2] + _eig_bound(n) * size[:2]
    norms = _skew_norm(normed[2:])
    err_sq = 2.0 * (n + _eig_bound(n) / _U) * _U * size[2:] ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        err_norm = np.where(norms > 0, err_sq / norms, np.sqrt(err_sq))
    err = np.concatenate([err_lam, product[2:] + err_norm])
    values = np.concatenate([lam, norms])
    rel = _relative_factor(phi)
    with np.errstate(invalid="ignore", over="ignore"):
        bound = np.where(rel == 0, err, err + rel * (np.abs(values) + err))
    bound = _finite_or_inf(bound)
    return (*values, *bound)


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
        raise ModelError(f"{owner}: workers must be a positive int or None, got {workers!r}")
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
