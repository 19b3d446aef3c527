"""Effective friction, gravity, the force QP/SOCP solvers, :func:`distribute_forces`
(batched) and :func:`preselect` (private; re-exported by :mod:`codesign.forces`).

Import convention::

    import codesign as cds
    from codesign.forces import distribute_forces, friction_limit
"""

from __future__ import annotations

import math
from functools import cache

import casadi as ca
import numpy as np
import scipy.sparse as sp

from codesign._util import cross, frozen
from codesign.contact import ContactLaw
from codesign.errors import ModelError
from codesign.forces._types import (
    _CHUNKS,
    _KKT_TOL,
    _LP_CUTS,
    _LP_TOL,
    _SOC_TOL,
    REASON_CONES,
    REASON_FEASIBLE,
    REASON_FMAX,
    REASON_FMIN_FMAX,
    ForceBatch,
    ForceDistribution,
    FrictionLimit,
    Preselection,
    _array,
    _force_scale,
    _frame,
    _geometry,
    _line_in_cones,
    _per_contact,
    _wrenches,
)

# ---------------------------------------------------------------------------
# effective friction and gravity
# ---------------------------------------------------------------------------


def friction_cone(law: ContactLaw, friction_margin: float = 1.0) -> float:
    """The co-design NLP's friction cone as a force ratio ``|f_t| / f_n`` [-].

    The NLP bounds the Walton loading slope, ``|c| ≤ friction_margin · slope_bound``
    (Prop. III.2's bound, docs/theory/contact.rst), so on the loading path its forces satisfy
    ``|f_t| ≤ force_ratio(friction_margin · slope_bound) · f_n``, never wider than
    Coulomb's ``μ``. This is the one definition of that cone: the force stage,
    the pre-selection, :func:`codesign.nlp.verify` and :func:`friction_limit` use it.

    Parameters
    ----------
    law : ContactLaw
    friction_margin : float
        Fraction in (0, 1] of the slope bound [-].

    Returns
    -------
    float
        ``min(|force_ratio(friction_margin · slope_bound)|, μ)``; for laws whose
        bound depends on the contact state (``HertzCoulomb``) ``friction_margin · μ``.
    """
    if not (0.0 < friction_margin <= 1.0):
        raise ModelError(
            f"friction_cone: friction_margin must be in (0, 1], got {friction_margin!r}"
        )
    try:
        ratio = abs(float(law.force_ratio(friction_margin * float(law.slope_bound()))))
    except ModelError:  # state-dependent bound (HertzCoulomb): ratio μ at the bound
        return float(law.mu) * friction_margin
    return float(min(ratio, float(law.mu)))


def friction_limit(
    law: ContactLaw, friction_margin: float = 1.0, pd_fraction: float = 0.5
) -> FrictionLimit:
    """The friction coefficient the force distribution may use.

    ``μ_eff = min(μ·friction_margin, force_ratio(slope_bound),
    force_ratio(pd_fraction·pd_slope_bound))``: Coulomb with a safety margin,
    Walton's bound on the loading slope as a force ratio, and the force ratio at
    a fraction of Prop. III.2's bound (the symmetric part of the contact stiffness
    stays positive definite with margin). For Hertz–Walton the second term equals
    μ exactly; for μ ≤ 1 and ν ∈ [0, 0.5] the third is larger (docs/theory/contact.rst).

    Parameters
    ----------
    law : ContactLaw
        The contact law.
    friction_margin : float, optional
        Factor in (0, 1] on μ [-]. Default 1.
    pd_fraction : float, optional
        Fraction in (0, 1) of ``law.pd_slope_bound()`` [-]. Default 0.5.

    Returns
    -------
    FrictionLimit

    Notes
    -----
    Laws whose friction bound depends on the contact state (``HertzCoulomb``
    needs ``R`` and ``δn``) have the force ratio μ at that bound by construction,
    so ``walton`` is μ for them.
    """
    owner = "friction_limit"
    if not (0.0 < friction_margin <= 1.0):
        raise ModelError(f"{owner}: friction_margin must be in (0, 1], got {friction_margin!r}")
    if not (0.0 < pd_fraction < 1.0):
        raise ModelError(f"{owner}: pd_fraction must be in (0, 1), got {pd_fraction!r}")
    walton = friction_cone(law)  # the NLP's cone at the full Walton bound
    pd = law.pd_slope_bound()
    values = {
        "coulomb": float(law.mu) * friction_margin,
        "walton": walton,
        "positive_definite": math.inf
        if math.isinf(pd)
        else float(law.force_ratio(pd_fraction * pd)),
    }
    binding = min(values, key=values.__getitem__)
    return FrictionLimit(values[binding], *values.values(), binding)


def gravity_wrench(mass: float, gravity=(0.0, -9.81), theta: float = 0.0) -> np.ndarray:
    """Weight of the object as a body-frame wrench ``(R(θ)ᵀ m g, 0)`` [N, N, N·m].

    Gravity acts at the centre of mass, the body origin, so its moment is zero.

    Parameters
    ----------
    mass : float
        Object mass [kg], ``> 0``.
    gravity : array_like, shape (2,)
        Gravitational acceleration in the world [m/s²].
    theta : float
        Object orientation θ [rad].
    """
    g = _array("gravity_wrench", "gravity", gravity, ((2,),), "m/s^2")
    if not (math.isfinite(mass) and mass > 0):
        raise ModelError(f"gravity_wrench: mass must be finite and > 0 [kg], got {mass!r}")
    c, s = math.cos(theta), math.sin(theta)
    return np.array([mass * (c * g[0] + s * g[1]), mass * (-s * g[0] + c * g[1]), 0.0])


# ---------------------------------------------------------------------------
# solvers, built once per number of contacts (and chunk size)
# ---------------------------------------------------------------------------


@cache
def _qp(k: int, m: int) -> tuple[ca.Function, ca.DM]:
    """The outer force QP for k contacts (DAQP, dual active set), mapped over m problems.

    Variables ``x = (f_n,0, f_t,0, f_n,1, …)`` in units of a force scale; rows: 3
    balance equalities, then per contact the two friction edges and two tangent
    cuts of the disc ``|F| ≤ f_max`` at ``±φ/2`` (``φ = atan μ``).
    """
    nx, na = 2 * k, 3 + 4 * k
    sparsity = {"h": ca.Sparsity.diag(nx), "a": ca.Sparsity.dense(na, nx)}
    solver = ca.conic(f"force_qp_k{k}", "daqp", sparsity, {"error_on_fail": False})
    hess = ca.repmat(ca.DM(ca.Sparsity.diag(nx), 2.0), 1, m)
    return (solver if m == 1 else solver.map(m, "serial")), hess


@cache
def _socp(k: int) -> ca.Function:
    """The exact problem, ``f_n² + f_t² ≤ f_max²`` as a constraint (IPOPT; p = balance, μ)."""
    x, a, b, mu = (
        ca.SX.sym("x", 2 * k),
        ca.SX.sym("a", 3, 2 * k),
        ca.SX.sym("b", 3),
        ca.SX.sym("mu", k),
    )
    fn, ft = x[0::2], x[1::2]
    g = ca.vertcat(a @ x - b, ft - mu * fn, -ft - mu * fn, fn**2 + ft**2)
    ipopt = {"print_level": 0, "sb": "yes", "tol": 1e-12, "constr_viol_tol": 1e-12}
    problem = {"x": x, "p": ca.vertcat(ca.vec(a), b, mu), "f": ca.sumsqr(x), "g": g}
    opts = {"ipopt": ipopt, "print_time": False, "error_on_fail": False}
    return ca.nlpsol(f"force_socp_k{k}", "ipopt", problem, opts)


def _balance(p, n, t, length, scale, w):
    """Scaled balance ``A x = b``: A (m, 3, 2k), b (m, 3); the moment row is divided by L."""
    m, k = n.shape[:2]
    a = np.empty((m, 3, 2 * k))
    a[:, 0:2, 0::2], a[:, 0:2, 1::2] = np.swapaxes(n, 1, 2), np.swapaxes(t, 1, 2)
    a[:, 2, 0::2] = cross(p, n) / length[:, None]
    a[:, 2, 1::2] = cross(p, t) / length[:, None]
    return a, -np.column_stack([w[:, 0], w[:, 1], w[:, 2] / length]) / scale[:, None]


def _solve_qp(a_bal, b_bal, mu, fmin, fmax):
    """Solve the outer QP of every row; return x, a KKT-certified flag and |F_i| (scaled)."""
    m, k = mu.shape
    nx, na = 2 * k, 3 + 4 * k
    half = 0.5 * np.arctan(mu)
    A = np.zeros((m, na, nx))
    A[:, :3] = a_bal
    rows, cols = 3 + 4 * np.arange(k), 2 * np.arange(k)
    cuts = [(-mu, 1.0), (-mu, -1.0), (np.cos(half), np.sin(half)), (np.cos(half), -np.sin(half))]
    for off, (cn, ct) in enumerate(cuts):
        A[:, rows + off, cols], A[:, rows + off, cols + 1] = cn, ct
    zero = np.zeros_like(fmax)
    lba = np.concatenate([b_bal, np.full((m, 4 * k), -np.inf)], axis=1)
    uba = np.concatenate([b_bal, np.stack([zero, zero, fmax, fmax], 2).reshape(m, 4 * k)], 1)
    lbx, ubx = np.stack([fmin, -fmax], 2).reshape(m, nx), np.stack([fmax, fmax], 2).reshape(m, nx)
    x, lam_a, lam_x = np.empty((m, nx)), np.empty((m, na)), np.empty((m, nx))
    start = 0
    while start < m:
        chunk = next((c for c in _CHUNKS if m - start >= c), _CHUNKS[-1]) if m > 1 else 1
        idx = np.minimum(np.arange(start, start + chunk), m - 1)  # pad with the last row
        solver, hess = _qp(k, chunk)
        a_in = np.transpose(A[idx], (1, 0, 2)).reshape(na, chunk * nx)
        out = solver(h=hess, g=np.zeros((nx, chunk)), a=a_in, lba=lba[idx].T, uba=uba[idx].T,
                     lbx=lbx[idx].T, ubx=ubx[idx].T)  # fmt: skip
        used = slice(start, min(start + chunk, m))
        n_used = used.stop - start
        x[used] = np.array(out["x"]).T[:n_used]
        lam_a[used], lam_x[used] = (
            np.array(out["lam_a"]).T[:n_used],
            np.array(out["lam_x"]).T[:n_used],
        )
        start = used.stop
    # ---- KKT certificate: primal feasibility, stationarity, dual sign + complementarity ----
    ax = np.einsum("mij,mj->mi", A, x)
    size = np.max(np.column_stack([np.abs(x), np.abs(b_bal), fmin]), axis=1) + 1e-300
    primal = np.max(np.concatenate([lba - ax, ax - uba, lbx - x, x - ubx], 1), 1, initial=0.0)
    stat = np.max(np.abs(2 * x + np.einsum("mij,mi->mj", A, lam_a) + lam_x), axis=1)
    comp = []
    for lam, val, lo, hi in ((lam_a, ax, lba, uba), (lam_x, x, lbx, ubx)):
        with np.errstate(invalid="ignore"):  # 0·inf in the branch np.where discards
            c = np.where(lam > 0, lam * (hi - val), 0.0) + np.where(lam < 0, lam * (lo - val), 0.0)
        comp.append(np.nan_to_num(np.abs(c), nan=np.inf))
    comp = np.max(np.concatenate(comp, axis=1), axis=1)
    dual = np.maximum(np.max(np.abs(lam_a), axis=1), np.max(np.abs(lam_x), axis=1))
    ok = (primal <= _KKT_TOL * size) & (stat <= _KKT_TOL * size) & np.all(np.isfinite(x), 1)
    ok &= comp <= _KKT_TOL * size * np.maximum(size, dual)
    return x, ok, np.hypot(x[:, 0::2], x[:, 1::2])


def _solve_socp(a_bal, b_bal, mu, fmin, fmax) -> tuple[np.ndarray | None, str]:
    """One exact solve by IPOPT; returns (x, status), x None unless solved and re-checked."""
    k = mu.shape[0]
    if 2 * k < 3:  # one contact: the balance alone fixes the force (least squares)
        x = np.linalg.lstsq(a_bal, b_bal, rcond=None)[0]
        status = "unique"
        return (x if _check(x, a_bal, b_bal, mu, fmin, fmax) else None), status
    solver = _socp(k)
    out = solver(
        x0=np.stack([np.maximum(fmin, 1e-3), np.zeros(k)], axis=1).ravel(),
        p=np.concatenate([a_bal.ravel(order="F"), b_bal, mu]),
        lbx=np.stack([fmin, -fmax], axis=1).ravel(),
        ubx=np.stack([fmax, fmax], axis=1).ravel(),
        lbg=np.concatenate([np.zeros(3), np.full(3 * k, -np.inf)]),
        ubg=np.concatenate([np.zeros(3 + 2 * k), fmax**2]),
    )
    status = solver.stats()["return_status"]
    x = np.array(out["x"]).ravel()
    solved = status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    return (x if solved and _check(x, a_bal, b_bal, mu, fmin, fmax) else None), status


def _check(x, a_bal, b_bal, mu, fmin, fmax) -> bool:
    """Balance, cones, f_min and f_max hold at x to 1e-8 relative (:func:`_check_rows`)."""
    rows = (np.asarray(v, dtype=float)[None] for v in (x, a_bal, b_bal, mu, fmin, fmax))
    return bool(_check_rows(*rows)[0])


def _two_contacts(a_bal, b_bal, mu, fmin, fmax=None):
    """k = 2 in closed form: the balance leaves one free internal force along a line.

    ``A x = b`` (3 × 4, rank 3) has the solutions ``x = x_p + λ z``: ``x_p`` the
    least-norm one, ``z`` the unit null vector (the squeeze along the contact
    line), ``x_p ⟂ z``, so ``Σ x² = |x_p|² + λ²``. Each linear constraint (``f_n ≥
    f_min``, both cone edges) bounds λ on one side and each disc ``|F_i| ≤ f_max``
    is a quadratic in λ, i.e. an interval; the optimum is the point of their
    intersection nearest to 0. All in the scaled units of :func:`_balance`.

    Returns
    -------
    x : ndarray (m, 4)
        The optimum (NaN where infeasible).
    code : ndarray of int (m,)
        0 optimal, 1 cones and ``f_min`` infeasible, 2 ``f_max`` infeasible,
        -1 degenerate (rank < 3: left to the general method).
    """
    m = a_bal.shape[0]
    u, sv, vt = np.linalg.svd(a_bal)  # (m,3,3), (m,3), (m,4,4)
    z = vt[:, 3]
    rank_ok = sv[:, 2] > 1e-10 * sv[:, 0]
    coef = np.einsum("mji,mj->mi", u, b_bal) / np.where(rank_ok[:, None], sv, 1.0)
    xp = np.einsum("mij,mi->mj", vt[:, :3], coef)
    size = 1.0 + np.max(np.abs(xp), axis=1)
    tol = 1e-12 * size
    lo, hi = np.full(m, -np.inf), np.full(m, np.inf)
    ok = rank_ok.copy()
    fn, ft = (xp[:, 0::2], z[:, 0::2]), (xp[:, 1::2], z[:, 1::2])
    for i in range(2):  # α + β λ ≤ 0 for f_min − f_n, f_t − μ f_n, −f_t − μ f_n
        for alpha, beta in (
            (fmin[:, i] - fn[0][:, i], -fn[1][:, i]),
            (ft[0][:, i] - mu[:, i] * fn[0][:, i], ft[1][:, i] - mu[:, i] * fn[1][:, i]),
            (-ft[0][:, i] - mu[:, i] * fn[0][:, i], -ft[1][:, i] - mu[:, i] * fn[1][:, i]),
        ):
            flat = np.abs(beta) <= 1e-14
            ok &= ~(flat & (alpha > tol))
            with np.errstate(divide="ignore", invalid="ignore"):
                root = -alpha / beta
            hi = np.where(~flat & (beta > 0), np.minimum(hi, root), hi)
            lo = np.where(~flat & (beta < 0), np.maximum(lo, root), lo)
    cones = ok & (lo <= hi + tol)
    ok = cones.copy()
    if fmax is not None:
        for i in range(2):  # |x_p,i + λ z_i|² ≤ f_max²: a λ² + 2 b λ + c ≤ 0
            xi, zi = xp[:, 2 * i : 2 * i + 2], z[:, 2 * i : 2 * i + 2]
            a, b = np.sum(zi**2, axis=1), np.sum(xi * zi, axis=1)
            c = np.sum(xi**2, axis=1) - np.minimum(fmax[:, i], 1e150) ** 2
            disc = b**2 - a * c
            flat = a <= 1e-28
            ok &= ~(flat & (c > 2 * tol * size))
            ok &= flat | (disc >= 0)
            with np.errstate(invalid="ignore", divide="ignore"):
                r = np.sqrt(np.maximum(disc, 0.0)) / np.where(flat, 1.0, a)
                mid = -b / np.where(flat, 1.0, a)
            lo = np.where(flat, lo, np.maximum(lo, mid - r))
            hi = np.where(flat, hi, np.minimum(hi, mid + r))
        ok &= lo <= hi + tol
    lam = np.clip(0.0, lo, np.maximum(lo, hi))
    x = np.where(ok[:, None], xp + lam[:, None] * z, np.nan)
    code = np.where(ok, 0, np.where(cones, 2, 1))
    return x, np.where(rank_ok, code, -1)


def _check_rows(x, a_bal, b_bal, mu, fmin, fmax) -> np.ndarray:
    """:func:`_check` of every row at once (NaN rows fail)."""
    fn, ft = x[:, 0::2], x[:, 1::2]
    big = np.maximum(np.max(np.abs(x), axis=1), np.max(np.abs(b_bal), axis=1))
    tol = 1e-8 * np.maximum(big, 1e-300)[:, None]
    with np.errstate(invalid="ignore"):
        ok = np.max(np.abs(np.einsum("mij,mj->mi", a_bal, x) - b_bal), axis=1) <= tol[:, 0]
        ok &= np.all(fn >= fmin - tol, axis=1) & np.all(np.abs(ft) <= mu * fn + tol, axis=1)
        ok &= np.all(np.hypot(fn, ft) <= fmax * (1 + 1e-8), axis=1)
    return ok & np.all(np.isfinite(x), axis=1)


def _block_diag(blocks: np.ndarray) -> sp.csr_matrix:
    """``scipy.sparse.block_diag(list(blocks), format="csr")`` of ``(m, r, c)`` dense blocks.

    The same matrix, every entry of every block stored (zeros too, as scipy
    does), built without a Python loop over the blocks.
    """
    m, r, c = blocks.shape
    indptr = np.arange(m * r + 1) * c
    cols = np.broadcast_to((np.arange(m)[:, None] * c + np.arange(c))[:, None, :], blocks.shape)
    return sp.csr_matrix((np.ascontiguousarray(blocks, dtype=float).ravel(), cols.ravel(),
                          indptr), shape=(m * r, m * c))  # fmt: skip


def _cone_lp(p, n, t, length, scale, w, mu, lb, fmax=None) -> np.ndarray:
    """Phase-1 LPs of all combinations in one sparse HiGHS solve; the least slack of each.

    Variables per combination: edge weights ``λ_i± ≥ 0`` (``F_i = Σ± λ_i± (n_i ± μ_i t_i)``)
    and slacks ``s± ≥ 0`` on the three balance rows. Rows: balance, ``λ_i+ + λ_i− ≥ lb_i``
    and, with ``fmax``, :data:`_LP_CUTS` tangent cuts ``f_n cos α + f_t sin α ≤ f_max``
    for α across ``[−φ, φ]`` — an OUTER polygon of the disc, so infeasible means
    infeasible. The blocks are independent, so each block's slack is its own minimum.
    """
    m, k = mu.shape
    nv = 2 * k + 6
    edges = np.stack([n + mu[..., None] * t, n - mu[..., None] * t], axis=2).reshape(m, 2 * k, 2)
    moment = cross(np.repeat(p, 2, axis=1), edges) / length[:, None]
    slack = np.broadcast_to(np.hstack([np.eye(3), -np.eye(3)]), (m, 3, 6))
    eq = np.concatenate([np.concatenate([np.swapaxes(edges, 1, 2), moment[:, None]], 1), slack], 2)
    pick = np.kron(np.eye(k), np.ones((1, 2)))  # (k, 2k): λ_i+ + λ_i−
    ub, rhs = [np.broadcast_to(-pick, (m, k, 2 * k))], [-lb]
    if fmax is not None:
        phi = np.arctan(mu)[..., None] * np.linspace(-1.0, 1.0, _LP_CUTS)  # (m, k, cuts)
        plus, minus = (
            np.cos(phi) + mu[..., None] * np.sin(phi),
            np.cos(phi) - mu[..., None] * np.sin(phi),
        )
        rows = np.zeros((m, k, _LP_CUTS, 2 * k))
        rows[:, np.arange(k), :, 2 * np.arange(k)] = np.moveaxis(plus, 0, 1)
        rows[:, np.arange(k), :, 2 * np.arange(k) + 1] = np.moveaxis(minus, 0, 1)
        ub.append(rows.reshape(m, k * _LP_CUTS, 2 * k))
        rhs.append(np.repeat(np.minimum(fmax, 1e20), _LP_CUTS, axis=1))
    ub = np.concatenate(
        [np.concatenate(ub, axis=1), np.zeros((m, sum(u.shape[1] for u in ub), 6))], 2
    )
    from scipy.optimize import linprog  # here: a worker that solves no LP never loads it

    res = linprog(
        np.tile(np.r_[np.zeros(2 * k), np.ones(6)], m),
        A_ub=_block_diag(ub),
        b_ub=np.concatenate(rhs, axis=1).ravel(),
        A_eq=_block_diag(eq),
        b_eq=(-np.column_stack([w[:, 0], w[:, 1], w[:, 2] / length]) / scale[:, None]).ravel(),
        method="highs",
    )
    if res.status != 0:  # cannot happen for a phase-1 LP: reject nothing
        return np.zeros(m)
    return res.x.reshape(m, nv)[:, 2 * k :].sum(axis=1)


# ---------------------------------------------------------------------------
# force distribution
# ---------------------------------------------------------------------------


def distribute_forces(points, normals, wrench, mu_eff, f_min, f_max) -> ForceDistribution:
    """Minimal-norm contact forces that hold one combination in equilibrium.

    ``min Σ|F_i|²`` s.t. ``Σ F_i + F_ext = 0``, ``Σ p_i × F_i + M_ext = 0``,
    ``|f_t,i| ≤ μ_eff,i f_n,i``, ``f_n,i ≥ f_min``, ``|F_i| ≤ f_max`` (docs/theory/codesign.rst);
    the method is in :func:`distribute_forces_batch`.

    Parameters
    ----------
    points : array_like, shape (k, 2)
        Contact points ``p_i`` in the body frame (origin at the centre of mass) [m].
    normals : array_like, shape (k, 2)
        Outward unit normals ``ν_i`` of the object [-].
    wrench : array_like, shape (3,), or None
        External force and moment on the object, body frame [N, N, N·m]; None = 0.
    mu_eff : float or array_like, shape (k,)
        Friction coefficient per contact [-], ``>= 0`` (see :func:`friction_limit`).
    f_min : float or array_like, shape (k,)
        Least normal force [N], ``>= 0``.
    f_max : float or array_like, shape (k,)
        Largest contact force magnitude [N], ``> 0``; ``inf`` for no limit.

    Returns
    -------
    ForceDistribution

    Raises
    ------
    ModelError
        Malformed input (shapes, non-finite values, non-unit normals, negative
        ``mu_eff`` or ``f_min``, ``f_max <= 0``). ``f_min > f_max`` is a result,
        not an error: the combination is infeasible with that reason.
    """
    p, nu = _geometry("distribute_forces", points, normals, batched=False)
    batch = distribute_forces_batch(p, nu, wrench, mu_eff, f_min, f_max, "distribute_forces")
    return batch.item(0)


def distribute_forces_batch(
    points, normals, wrench, mu_eff, f_min, f_max, _owner: str = "distribute_forces_batch"
) -> ForceBatch:
    """:func:`distribute_forces` for ``m`` combinations of ``k`` contacts at once.

    Parameters
    ----------
    points, normals : array_like, shape (m, k, 2)
        Contact points [m] and outward unit normals [-], body frame.
    wrench : array_like, shape (3,) or (m, 3), or None
        External wrench on the object [N, N, N·m], body frame; None = zero.
    mu_eff, f_min, f_max : float or array_like, shape (k,) or (m, k)
        As in :func:`distribute_forces`.

    Returns
    -------
    ForceBatch

    Notes
    -----
    The result is exact to solver tolerance (~1e-9 relative for the QP, ~1e-8
    for IPOPT, both re-checked), never an approximation of ``|F_i| ≤ f_max``:

    1. ``f_min > f_max`` at a contact: infeasible, reason ``"f_min > f_max"``.
       Two contacts (k = 2) are then solved in closed form: the balance leaves
       one internal force along the contact line, every constraint is an
       interval of it and the optimum the point of their intersection nearest
       to the least-norm balance (re-checked; degenerate rows go on below).
    2. The QP with the disc replaced by an OUTER polygon (``f_n ≤ f_max``,
       ``|f_t| ≤ f_max``, tangent cuts at ``±φ/2``) is solved by DAQP through
       ``casadi.conic``, built once per ``k`` and mapped over chunks of
       combinations. An answer is used only with a KKT certificate (primal and
       dual feasibility, complementarity, stationarity ≤ 1e-9 relative). If it
       also has ``|F_i| ≤ f_max`` it is the exact optimum (the optimum of a
       relaxation that is feasible for the original problem).
    3. The rest get a sparse phase-1 LP (HiGHS, one call for all) with the cones
       and ``f_n ≥ f_min``: infeasible means "friction cones cannot balance the
       load". Those that pass get a second one that adds a finer outer polygon of
       the disc (9 tangent cuts per cone): infeasible means "exceeds f_max". Both
       are certificates (relaxations of the true problem).
    4. What remains (the disc is active or nearly so) is solved with the disc as
       a constraint by IPOPT — convex, so its optimum is global — and re-checked;
       a failure is status ``"solver_failed"`` with IPOPT's status as the reason,
       except ``Infeasible_Problem_Detected`` (reason f_max; a locally
       infeasible point of a convex problem is globally infeasible). With one
       contact the balance alone fixes the force (least squares, then checked).

    Forces are scaled by ``max(f_min, |F_ext|, |M_ext|/L)`` and the moment row by
    ``L = max |p_i|``.
    """
    owner = _owner
    p, nu = _geometry(owner, points, normals, batched=True)
    m, k = p.shape[:2]
    w = _wrenches(owner, wrench, m)
    mu = _per_contact(owner, "mu_eff", mu_eff, m, k, "-")
    fmin = _per_contact(owner, "f_min", f_min, m, k, "N")
    fmax = _per_contact(owner, "f_max", f_max, m, k, "N")
    if np.any(fmax <= 0):
        raise ModelError(f"{owner}: f_max must be > 0 [N] (inf for no limit), got {f_max!r}")
    n, t, length = _frame(p, nu)
    scale = _force_scale(w, length, fmin)
    a_bal, b_bal = _balance(p, n, t, length, scale, w)
    fmin_s, fmax_s = fmin / scale[:, None], fmax / scale[:, None]

    x = np.full((m, 2 * k), np.nan)
    status = np.full(m, "infeasible", dtype=object)
    reason = np.full(m, REASON_FMIN_FMAX, dtype=object)
    solver = np.full(m, "", dtype=object)
    idx = np.flatnonzero(~np.any(fmin > fmax, axis=1))
    if k == 2 and idx.size:  # ---- 2a. two contacts: closed form, re-checked ----
        xc, code = _two_contacts(a_bal[idx], b_bal[idx], mu[idx], fmin_s[idx], fmax_s[idx])
        good = (code == 0) & _check_rows(xc, a_bal[idx], b_bal[idx], mu[idx], fmin_s[idx],
                                         fmax_s[idx])  # fmt: skip
        x[idx[good]], status[idx[good]], reason[idx[good]] = xc[good], "optimal", REASON_FEASIBLE
        for value, why in ((1, REASON_CONES), (2, REASON_FMAX)):
            reason[idx[code == value]] = why
        solver[idx[good | (code > 0)]] = "closed_form"
        idx = idx[~good & (code <= 0)]  # degenerate or not re-checked: the general method
    if idx.size:  # ---- 2. outer QP ----
        xq, ok, mag = _solve_qp(a_bal[idx], b_bal[idx], mu[idx], fmin_s[idx], fmax_s[idx])
        inside = ok & np.all(mag <= fmax_s[idx] * (1 + _SOC_TOL), axis=1)
        done = idx[inside]
        x[done], status[done], reason[done] = xq[inside], "optimal", REASON_FEASIBLE
        solver[done] = "daqp"
        idx = idx[~inside]
    for with_disc in (False, True):  # ---- 3. LP certificates: cones, then cones + disc ----
        if idx.size:
            args = (p[idx], n[idx], t[idx], length[idx], scale[idx], w[idx], mu[idx], fmin_s[idx])
            out = _cone_lp(*args, fmax=fmax_s[idx] if with_disc else None) > _LP_TOL
            reason[idx[out]] = REASON_FMAX if with_disc else REASON_CONES
            solver[idx[out]] = "linprog"
            idx = idx[~out]
    for j in idx:  # ---- 4. exact cone problem ----
        xj, st = _solve_socp(a_bal[j], b_bal[j], mu[j], fmin_s[j], fmax_s[j])
        solver[j] = "ipopt" if k > 1 else "lstsq"
        if xj is not None:
            x[j], status[j], reason[j] = xj, "optimal", REASON_FEASIBLE
        elif st in ("Infeasible_Problem_Detected", "unique"):
            reason[j] = REASON_FMAX
        else:
            status[j], reason[j] = "solver_failed", f"IPOPT: {st}"

    feasible = status == "optimal"
    x = x * scale[:, None]
    f_n, f_t = x[:, 0::2], x[:, 1::2]
    return ForceBatch(
        frozen(feasible, bool), frozen(status, str), frozen(reason, str),
        frozen(f_n), frozen(f_t), frozen(f_n[..., None] * n + f_t[..., None] * t),
        frozen(np.where(feasible, np.sum(x**2, axis=1), np.nan)), frozen(solver, str),
    )  # fmt: skip


# ---------------------------------------------------------------------------
# pre-selection
# ---------------------------------------------------------------------------


def preselect(points, normals, mu_eff, wrench=None, f_min: float = 0.0) -> Preselection:
    """Reject combinations that cannot be in equilibrium within the friction cones.

    Riedel et al.'s (2010) pre-selection in the friction-cone form of docs/theory/codesign.rst. It
    is a necessary condition for :func:`distribute_forces` (``f_max`` is ignored), so
    it never rejects a combination that has a feasible distribution (for a zero
    load: with ``f_min > 0``, i.e. every pad pressing).

    - Zero load (``wrench`` None or zero): an internal force must press every
      contact (``f_n > 0``); the test is homogeneous, so it is exact for every
      ``f_min > 0`` when ``f_max = ∞``. For ``k = 2`` it is Bloss's (1993) two-contact
      test in closed form: the line between the contacts lies in both closed cones.
    - Otherwise ``−wrench`` must be in the cone spanned by the friction-cone edges
      with ``f_n ≥ f_min`` at every contact.

    - Loaded, ``k = 2``: the force stage's closed-form interval test with the
      cones and ``f_min`` only (its ``f_min`` relaxed by 1e-9, so it never rejects
      what the force stage accepts).

    The LPs of the other combinations are one sparse phase-1 ``linprog`` (HiGHS) call.

    Parameters
    ----------
    points, normals : array_like, shape (k, 2) or (m, k, 2)
        Contact points [m] and outward unit normals [-], body frame.
    mu_eff : float or array_like, shape (k,) or (m, k)
        Friction coefficients [-], ``>= 0``.
    wrench : array_like, shape (3,) or (m, 3), optional
        External wrench [N, N, N·m], body frame. Default zero.
    f_min : float, optional
        Least normal force [N] for a non-zero wrench. Default 0 (the pure cone
        condition); pass the force stage's ``f_min`` for a sharper test.

    Returns
    -------
    Preselection
        Arrays over ``m`` (``m = 1`` for a single ``(k, 2)`` combination).

    Notes
    -----
    Borderline cases are kept: a 1e-9 tolerance on the cone test and 1e-7 (of
    the force scale) on the LP slack.
    """
    owner = "preselect"
    p, nu = _geometry(owner, points, normals, batched=np.ndim(points) == 3)
    m, k = p.shape[:2]
    mu = _per_contact(owner, "mu_eff", mu_eff, m, k, "-")
    w = _wrenches(owner, wrench, m)
    if not (math.isfinite(f_min) and f_min >= 0):
        raise ModelError(f"{owner}: f_min must be finite and >= 0 [N], got {f_min!r}")
    n, t, length = _frame(p, nu)
    feasible = np.ones(m, dtype=bool)
    reasons = np.full(m, REASON_FEASIBLE, dtype=object)
    zero = ~np.any(w, axis=1)
    lp = np.ones(m, dtype=bool)
    if k == 2:
        closed = zero & (np.linalg.norm(p[:, 1] - p[:, 0], axis=1) > 1e-12 * length)
        ok = _line_in_cones(p, n, t, mu, strict=False)
        feasible[closed] = ok[closed]
        reasons[closed & ~ok] = "the line between the contacts leaves a friction cone"
        lp = ~closed
    scale = np.where(zero, 1.0, _force_scale(w, length, np.full(m, f_min)))
    lb = np.where(zero[:, None], 1.0, f_min / scale[:, None]) * np.ones((m, k))
    if k == 2 and np.any(lp):  # loaded: the interval test of the force stage, cones only
        idx = np.flatnonzero(lp)
        a_bal, b_bal = _balance(p[idx], n[idx], t[idx], length[idx], scale[idx], w[idx])
        # f_min relaxed by 1e-9: never stricter than the force stage's own test
        _, code = _two_contacts(a_bal, b_bal, mu[idx], lb[idx] * (1 - 1e-9))
        feasible[idx[code == 1]] = False
        reasons[idx[code == 1]] = "no forces in the friction cones balance the load"
        lp[idx[code >= 0]] = False  # decided; degenerate rows go to the LP
    idx = np.flatnonzero(lp)
    if idx.size:
        bad = _cone_lp(p[idx], n[idx], t[idx], length[idx], scale[idx], w[idx], mu[idx], lb[idx])
        bad = idx[bad > _LP_TOL]
        feasible[bad] = False
        reasons[bad] = np.where(
            zero[bad],
            "no internal force in the friction cones presses every contact",
            "no forces in the friction cones balance the load",
        )
    return Preselection(frozen(feasible, bool), tuple(str(r) for r in reasons))
