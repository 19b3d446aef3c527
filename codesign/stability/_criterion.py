"""The stability criterion of docs/theory/stability.rst, sound in float64 (private; re-exported
by :mod:`codesign.stability`).

Import convention::

    import codesign as cds
    from codesign.stability import criterion
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from codesign.stability._numeric import (
    _U,
    _eig_bound,
    _finite_or_inf,
    _fro,
    _normaliser,
    _product_bound,
    _relative_factor,
    _scalar_or_array,
    _skew,
    _sym,
    _systems,
    _threaded,
)

__all__ = ["Criterion", "criterion"]

_MARGIN_FLOOR = 16.0 * _U
"""Least worst-case margin that certifies: covers the rounding of the margin formula [-]."""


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
    r"""Evaluate the stability criterion of docs/theory/stability.rst (vectorised), sound in
    float64.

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
    :math:`\gamma < \sqrt{\alpha}\,\beta` (the multi-contact paper); the natural-compliance
    paper's printed :math:`\gamma < \sqrt{\alpha\beta}` is dimensionally wrong and is not used.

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
