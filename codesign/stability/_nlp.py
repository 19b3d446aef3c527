"""Smooth NLP encodings of stability: :func:`criterion_constraints` and
:func:`lyapunov_constraints` with their blocks (private; re-exported by
:mod:`codesign.stability`).

Import convention::

    import codesign as cds
    from codesign.stability import criterion, decay_rate
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import casadi as ca
import numpy as np
import scipy.linalg

from codesign._util import positive
from codesign.errors import ModelError
from codesign.stability._blocks import (
    _SYMBOLIC,
    ConstraintBlock,
    _as_symbolic,
    _cholesky_guess,
    _symbol_class,
    _symbolic_cholesky,
    _symbolic_congruence,
    _tril_matrix,
    _tril_pairs,
    psd_cholesky,
)
from codesign.stability._numeric import _cholesky, _inverse_factor, _skew, _sym, _systems

__all__ = ["CriterionBlock", "LyapunovBlock", "criterion_constraints", "lyapunov_constraints"]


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
        Decision variable ``ĝ = γ̂/β̂`` [-], the ratio of the theory pages' divided form.
    d_hat : casadi.SX or casadi.MX
        Decision variable ``d̂ = δ̂/β̂`` [-].
    gamma_hat, delta_hat : casadi.SX or casadi.MX
        The expressions ``γ̂ = ĝβ̂ ≥ γ/ω0²`` and ``δ̂ = d̂β̂ ≥ δ/ω0`` [-].
    margin : casadi.SX or casadi.MX
        ``1 − (γ̂² + β̂γ̂δ̂)/(α̂β̂²) = 1 − (ĝ² + β̂ĝd̂)/α̂`` [-], a lower bound of
        the true margin at a feasible point, usable as an objective (the
        constraints imply ``α̂ ≥ ε``). Its ``α̂`` is guarded, ``max(α̂, ε)``: the
        same at every feasible point, finite (with its derivatives) at the
        bound ``α̂ = 0`` outside them.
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


def _normalised_numeric(D: Any, Kp: Any, Kd: Any, owner: str) -> tuple[np.ndarray, np.ndarray]:
    """Numeric ``L_D⁻¹ K L_D⁻ᵀ`` of ``Kp`` and ``Kd`` for one system."""
    D, Kp, Kd, batch = _systems(owner, D, Kp, Kd)
    if batch:
        raise ModelError(f"{owner}: takes one system, got batch shape {batch}")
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
    skew_floor: float = 0.0,
) -> CriterionBlock:
    r"""Smooth, non-dimensional NLP encoding of the stability criterion (docs/theory/stability.rst).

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
    skew_floor : float, optional
        Smoothing of the skew-norm bounds [-]: ``ĝ² ≥ ‖N_P,as‖²/(2β̂²) + f²`` (and
        ``d̂`` alike), conservative by at most ``f`` in ``ĝ`` and ``d̂``. With
        ``f = 0`` (default) the bounds meet their variables' lower bound 0 where a
        skew part vanishes, a corner at which the constraint gradients vanish and
        IPOPT crawls when the objective presses toward it (the refinement does).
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
    codesign.errors.ModelError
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

    With :math:`m_{\min} = 0`, ``c`` is the theory pages' divided inequality
    :math:`\hat\alpha - \hat g\hat\delta - \hat g^2 \ge \varepsilon` (the criterion
    :math:`\hat\alpha\hat\beta^2 - \hat\beta\hat\gamma\hat\delta - \hat\gamma^2`
    divided by :math:`\hat\beta^2`); otherwise it is :math:`m \ge m_{\min} + \varepsilon/\hat\alpha`
    for the margin :math:`m = 1 - (\hat g^2 + \hat g\hat\delta)/\hat\alpha`, which is
    invariant under the time scaling. Every feasible point certifies the system:
    :math:`\alpha \ge \hat\alpha\omega_0^2`, :math:`\beta \ge \hat\beta\omega_0`,
    :math:`\gamma \le \hat g\hat\beta\omega_0^2`, :math:`\delta \le \hat d\hat\beta\omega_0`.

    Scaling. The PSD constraints are congruent (by :math:`L_D`) to the theory pages'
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
    omega0 = positive(owner, "omega0", omega0, "rad/s")
    eps = positive(owner, "eps", eps, "-")
    beta_min = positive(owner, "beta_min", beta_min, "-")
    if not isinstance(name, str) or not name:
        raise ModelError(f"{owner}: name must be a non-empty string, got {name!r}")
    if not isinstance(margin_min, _SYMBOLIC):
        m = float(margin_min)
        if not (0.0 <= m < 1.0):
            raise ModelError(f"{owner}: margin_min must be in [0, 1) [-], got {margin_min!r}")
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
    floor2 = float(skew_floor) ** 2  # ĝ, d̂ ≥ √(‖·‖² + floor²): smooth where a skew part is 0
    g_gamma = 0.5 * ca.sumsqr(0.5 * (Np - Np.T) / beta_hat) + floor2 - g_hat**2  # ≤ 0
    g_delta = 0.5 * ca.sumsqr(0.5 * (Nq - Nq.T) / beta_hat) + floor2 - d_hat**2  # ≤ 0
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
        # α̂ ≥ ε/(1 − m_min) ≥ ε at every feasible point (the criterion row), so the guard
        # changes nothing there; at α̂ = 0 (a start below the certified region, clipped to
        # the bound) it keeps the margin and its derivatives finite instead of 0/0
        margin=1 - (g_hat**2 + g_hat * delta_hat) / ca.fmax(alpha_hat, eps),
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
            raise ModelError(
                f"{owner}: {label} must be {n}x{n} like D, got {K.size1()}x{K.size2()}"
            )
    return D, Kp, Kd


def _descriptor_numeric(
    D: Any, Kp: Any, Kd: Any, omega0: float, owner: str
) -> tuple[np.ndarray, np.ndarray]:
    """Numeric ``E = blkdiag(I, D)`` and ``Ã = [[0, I], [−Kp/ω0², −Kd/ω0]]``."""
    D, Kp, Kd, batch = _systems(owner, D, Kp, Kd)
    if batch:
        raise ModelError(f"{owner}: takes one system, got batch shape {batch}")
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
    codesign.errors.ModelError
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
    omega0 = positive(owner, "omega0", omega0, "rad/s")
    eps = positive(owner, "eps", eps, "-")
    kappa = positive(owner, "kappa", kappa, "-")
    if kappa <= 1.0:
        raise ModelError(f"{owner}: kappa must be > 1 [-] (P ⪰ I needs trace P ≥ 2n), got {kappa}")
    try:
        sigma_min = float(sigma_min)
    except (TypeError, ValueError) as exc:
        raise ModelError(f"{owner}: sigma_min must be a number [1/s], got {sigma_min!r}") from exc
    if not math.isfinite(sigma_min):
        raise ModelError(f"{owner}: sigma_min must be finite [1/s], got {sigma_min}")
    if not isinstance(name, str) or not name:
        raise ModelError(f"{owner}: name must be a non-empty string, got {name!r}")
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
