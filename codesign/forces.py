"""Contact force distribution, pre-selection, contact loading and classical grasp quality.

Step 2 of Algorithm 6.1 (MODEL.md §7) and seed 003's pre-selection, with the
conventions of :mod:`codesign.model`: contact ``i`` sits at the object point
``p_i`` (body frame, origin at the centre of mass) with the OUTWARD unit normal
``ν_i``; the force on the object is ``F_i = f_n n_i + f_t t_i`` with
``n_i = −ν_i`` (into the object) and ``t_i = Ĵ n_i``, ``Ĵ = [[0, −1], [1, 0]]``.
Equilibrium: ``Σ F_i + F_ext = 0`` and ``Σ p_i × F_i + M_ext = 0`` (planar
cross ``a × b = a_x b_y − a_y b_x``). The external wrench ``(F_ext, M_ext)``
[N, N, N·m] is given in the body frame and includes gravity when the caller adds
it (:func:`gravity_wrench`).

- :func:`distribute_forces` / :func:`distribute_forces_batch`: ``min Σ|F_i|²``
  s.t. balance, ``|f_t| ≤ μ_eff f_n``, ``f_n ≥ f_min``, ``|F_i| ≤ f_max`` (exact).
- :func:`preselect`: cheap necessary test of equilibrium within the friction cones.
- :func:`contact_loading`: penetrations by the inverse law, pad centres and the
  straight approach path of each pad (Walton's linear loading ``δt = c δn``).
- :func:`force_closure`, :func:`two_contact_force_closure`, :func:`ferrari_canny`,
  :func:`grasp_quality`: classical quality, comparable with GraspIt!/Dex-Net.
- :func:`friction_limit`: the effective friction coefficient ``μ_eff``.

Import convention::

    import codesign as cds
    from codesign.forces import distribute_forces, friction_limit

    mu_eff = friction_limit(law).mu_eff
    result = distribute_forces(points, normals, wrench, mu_eff, f_min=0.5, f_max=50.0)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import casadi as ca
import numpy as np
import scipy.sparse as sp
from scipy.optimize import linprog
from scipy.spatial import ConvexHull, QhullError

from codesign.contact import ContactLaw, effective_radius
from codesign.errors import ModelError

__all__ = [
    "ContactLoading",
    "ForceBatch",
    "ForceDistribution",
    "FrictionLimit",
    "GraspQuality",
    "Preselection",
    "contact_loading",
    "distribute_forces",
    "distribute_forces_batch",
    "ferrari_canny",
    "force_closure",
    "friction_limit",
    "grasp_quality",
    "gravity_wrench",
    "preselect",
    "primitive_wrenches",
    "two_contact_force_closure",
]

_KKT_TOL = 1e-9  # relative KKT residual accepted from the QP solver
_SOC_TOL = 1e-9  # relative excess of |F_i| over f_max accepted as rounding
_LP_TOL = 1e-7  # phase-1 slack (units of the force scale) below which an LP is feasible
_LP_CUTS = 9  # tangent cuts of |F| ≤ f_max across each cone in the outer LP
_CHUNKS = (128, 16)  # sizes of the mapped QP solvers (the last chunk is padded)
REASON_FEASIBLE = "feasible"
REASON_FMIN_FMAX = "f_min > f_max"
REASON_CONES = "friction cones cannot balance the load with f_n >= f_min"
REASON_FMAX = "exceeds f_max: no balancing forces within |F_i| <= f_max"


def _frozen(value, dtype=float) -> np.ndarray:
    arr = np.array(value, dtype=dtype)
    arr.setflags(write=False)
    return arr


# ---------------------------------------------------------------------------
# results
# ---------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class ForceDistribution:
    """Optimal contact forces of one combination (body frame).

    Parameters
    ----------
    feasible : bool
        True iff balancing forces exist within all limits.
    status : str
        ``"optimal"``, ``"infeasible"`` or ``"solver_failed"``.
    reason : str
        ``"feasible"`` or why not: ``"f_min > f_max"``, the friction cones cannot
        balance the load, it exceeds f_max, or the solver's status.
    f_n, f_t : ndarray, shape (k,)
        Normal and tangential force components [N]; NaN if infeasible.
    forces : ndarray, shape (k, 2)
        Contact forces ``F_i`` on the object [N]; NaN if infeasible.
    objective : float
        ``Σ |F_i|²`` [N²]; NaN if infeasible.
    solver : str
        What decided: ``"daqp"`` (the QP), ``"ipopt"`` (the exact cone problem),
        ``"lstsq"`` (one contact), ``"linprog"`` (an LP infeasibility
        certificate) or ``""``.
    """

    feasible: bool
    status: str
    reason: str
    f_n: np.ndarray
    f_t: np.ndarray
    forces: np.ndarray
    objective: float
    solver: str = ""

    @property
    def k(self) -> int:
        """Number of contacts."""
        return self.f_n.shape[0]


@dataclass(frozen=True, eq=False)
class ForceBatch:
    """The fields of :class:`ForceDistribution` as arrays over ``m`` combinations.

    ``feasible, status, reason, objective, solver`` have shape (m,), ``f_n, f_t``
    (m, k) [N], ``forces`` (m, k, 2) [N]. ``batch[j]`` or ``batch.item(j)`` is
    the :class:`ForceDistribution` of combination ``j``.
    """

    feasible: np.ndarray
    status: np.ndarray
    reason: np.ndarray
    f_n: np.ndarray
    f_t: np.ndarray
    forces: np.ndarray
    objective: np.ndarray
    solver: np.ndarray

    def __len__(self) -> int:
        return self.feasible.shape[0]

    def __getitem__(self, j: int) -> ForceDistribution:
        return self.item(j)

    def item(self, j: int) -> ForceDistribution:
        """The result of combination ``j``."""
        j = int(j)
        return ForceDistribution(
            bool(self.feasible[j]), str(self.status[j]), str(self.reason[j]),
            _frozen(self.f_n[j]), _frozen(self.f_t[j]), _frozen(self.forces[j]),
            float(self.objective[j]), str(self.solver[j]),
        )  # fmt: skip


@dataclass(frozen=True, eq=False)
class Preselection:
    """Result of :func:`preselect`: ``feasible`` (m,) bool and one reason per combination.

    ``feasible[j]`` is False only where equilibrium within the friction cones is
    impossible; ``reasons[j]`` is ``"feasible"`` or why it was rejected.
    """

    feasible: np.ndarray
    reasons: tuple[str, ...]


@dataclass(frozen=True, eq=False)
class ContactLoading:
    """Penetrations, pad placement and straight approach path per contact (body frame).

    Parameters
    ----------
    R, dn, c, dt : ndarray, shape (k,)
        Effective radius [m], normal penetration δn [m], Walton slope ``c = δt/δn``
        [-] and tangential displacement ``δt = c δn`` [m].
    normals, tangents : ndarray, shape (k, 2)
        ``n_i = −ν_i`` (into the object) and ``t_i = Ĵ n_i`` [-].
    pad_centres : ndarray, shape (k, 2)
        ``y_cc = p + (r − δn) ν`` [m] (MODEL.md §2).
    approach : ndarray, shape (k, 2)
        Unit direction ``u = (n + c t)/√(1 + c²)`` of the pad's motion relative to
        the object along the linear loading path [-].
    start_centres : ndarray, shape (k, 2)
        First-touch pad centre ``y_cc − δn (n + c t)`` [m].
    within_friction, positive_definite : ndarray of bool, shape (k,)
        ``|c| ≤ law.slope_bound`` and ``|c| < law.pd_slope_bound()`` (Prop. III.2).
    """

    R: np.ndarray
    dn: np.ndarray
    c: np.ndarray
    dt: np.ndarray
    normals: np.ndarray
    tangents: np.ndarray
    pad_centres: np.ndarray
    approach: np.ndarray
    start_centres: np.ndarray
    within_friction: np.ndarray
    positive_definite: np.ndarray


@dataclass(frozen=True)
class FrictionLimit:
    """The effective friction coefficient and the three bounds it is the minimum of.

    Parameters
    ----------
    mu_eff : float
        ``min(coulomb, walton, positive_definite)`` [-].
    coulomb : float
        ``μ · friction_margin`` [-].
    walton : float
        ``law.force_ratio(law.slope_bound())`` [-], the force ratio at Walton's bound.
    positive_definite : float
        ``law.force_ratio(pd_fraction · law.pd_slope_bound())`` [-]; ``inf`` when the
        law's stiffness is positive definite for every slope.
    binding : str
        Name of the bound that equals ``mu_eff``.
    """

    mu_eff: float
    coulomb: float
    walton: float
    positive_definite: float
    binding: str


@dataclass(frozen=True)
class GraspQuality:
    """Force closure, Ferrari–Canny ε [-] (0 without closure) and the torque length [m]."""

    force_closure: bool
    epsilon: float
    torque_scale: float


# ---------------------------------------------------------------------------
# input checks and geometry
# ---------------------------------------------------------------------------


def _array(owner: str, name: str, value, shapes: tuple[tuple, ...], unit: str) -> np.ndarray:
    """Float array with one of ``shapes`` (``-1`` matches any size)."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ModelError(f"{owner}: {name} must be numbers [{unit}], got {value!r}") from None
    for s in shapes:
        if arr.ndim == len(s) and all(b in (a, -1) for a, b in zip(arr.shape, s, strict=True)):
            return arr
    want = " or ".join(str(s).replace("-1", "any") for s in shapes)
    raise ModelError(f"{owner}: {name} must have shape {want} [{unit}], got {arr.shape}")


def _geometry(owner: str, points, normals, batched: bool) -> tuple[np.ndarray, np.ndarray]:
    """Points and unit normals as (m, k, 2) arrays (m = 1 unless ``batched``)."""
    shape = ((-1, -1, 2),) if batched else ((-1, 2),)
    p = _array(owner, "points", points, shape, "m")
    nu = _array(owner, "normals", normals, shape, "-")
    if nu.shape != p.shape:
        raise ModelError(
            f"{owner}: normals must have the shape of points {p.shape}, got {nu.shape}"
        )
    if p.shape[-2] < 1:
        raise ModelError(f"{owner}: points must hold at least one contact, got {p.shape}")
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(nu))):
        raise ModelError(f"{owner}: points and normals must be finite")
    err = np.abs(np.linalg.norm(nu, axis=-1) - 1.0)
    if np.any(err > 1e-9):
        bad = float(np.linalg.norm(nu, axis=-1).flat[int(np.argmax(err))])
        raise ModelError(f"{owner}: normals must be unit vectors, got a norm of {bad!r}")
    return (p, nu) if batched else (p[None], nu[None])


def _per_contact(owner: str, name: str, value, m: int, k: int, unit: str) -> np.ndarray:
    """A scalar, (k,) or (m, k) value ``>= 0`` broadcast to (m, k); only f_max may be inf."""
    arr = _array(owner, name, value, ((), (k,), (m, k)), unit)
    if np.any(np.isnan(arr)) or np.any(arr < 0) or (name != "f_max" and np.any(np.isinf(arr))):
        raise ModelError(f"{owner}: {name} must be finite and >= 0 [{unit}], got {value!r}")
    return np.broadcast_to(arr, (m, k)).astype(float)


def _wrenches(owner: str, wrench, m: int) -> np.ndarray:
    if wrench is None:
        return np.zeros((m, 3))
    w = _array(owner, "wrench", wrench, ((3,), (m, 3)), "N, N, N·m")
    if not np.all(np.isfinite(w)):
        raise ModelError(f"{owner}: wrench must be finite [N, N, N·m], got {wrench!r}")
    return np.broadcast_to(w, (m, 3)).astype(float)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _frame(p: np.ndarray, nu: np.ndarray):
    """Contact frames ``n = −ν``, ``t = Ĵ n`` and the length scale ``L = max |p_i|`` (m,)."""
    n = -nu
    t = np.stack([-n[..., 1], n[..., 0]], axis=-1)
    return n, t, np.maximum(np.max(np.linalg.norm(p, axis=-1), axis=-1), 1e-12)


def _force_scale(w: np.ndarray, length: np.ndarray, f_min: np.ndarray) -> np.ndarray:
    """max(f_min, |F_ext|, |M_ext|/L) per combination [N], 1 where all vanish."""
    s = np.max(np.column_stack([f_min, np.hypot(w[:, 0], w[:, 1]), np.abs(w[:, 2]) / length]), 1)
    return np.where(s > 0, s, 1.0)


def _line_in_cones(p, n, t, mu, strict: bool) -> np.ndarray:
    """Seed 004 for k = 2: the contact line lies in both friction cones (either orientation)."""
    d = p[:, 1] - p[:, 0]
    dist = np.linalg.norm(d, axis=1)
    u = d / np.where(dist > 0, dist, 1.0)[:, None]

    def inside(direction, i):
        un, ut = np.sum(direction * n[:, i], 1), np.abs(np.sum(direction * t[:, i], 1))
        return (un > 0) & ((ut < mu[:, i] * un) if strict else (ut <= mu[:, i] * un + 1e-9))

    return (dist > 0) & ((inside(u, 0) & inside(-u, 1)) | (inside(-u, 0) & inside(u, 1)))


# ---------------------------------------------------------------------------
# effective friction and gravity
# ---------------------------------------------------------------------------


def friction_limit(
    law: ContactLaw, friction_margin: float = 1.0, pd_fraction: float = 0.5
) -> FrictionLimit:
    """The friction coefficient the force distribution may use.

    ``μ_eff = min(μ·friction_margin, force_ratio(slope_bound),
    force_ratio(pd_fraction·pd_slope_bound))``: Coulomb with a safety margin,
    Walton's bound on the loading slope as a force ratio, and the force ratio at
    a fraction of Prop. III.2's bound (the symmetric part of the contact stiffness
    stays positive definite with margin). For Hertz–Walton the second term equals
    μ exactly; for μ ≤ 1 and ν ∈ [0, 0.5] the third is larger (MODEL.md §3).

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
    try:
        walton = float(law.force_ratio(law.slope_bound()))
    except ModelError:  # state-dependent bound (HertzCoulomb): ratio μ at the bound
        walton = float(law.mu)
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
    a[:, 2, 0::2] = _cross(p, n) / length[:, None]
    a[:, 2, 1::2] = _cross(p, t) / length[:, None]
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
    """Balance, cones, f_min and f_max hold at x to 1e-8 relative."""
    fn, ft = x[0::2], x[1::2]
    tol = 1e-8 * max(np.abs(x).max(), np.abs(b_bal).max(), 1e-300)
    return bool(
        np.abs(a_bal @ x - b_bal).max() <= tol
        and np.all(fn >= fmin - tol)
        and np.all(np.abs(ft) <= mu * fn + tol)
        and np.all(np.hypot(fn, ft) <= fmax * (1 + 1e-8))
    )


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
    moment = _cross(np.repeat(p, 2, axis=1), edges) / length[:, None]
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
    res = linprog(
        np.tile(np.r_[np.zeros(2 * k), np.ones(6)], m),
        A_ub=sp.block_diag(list(ub), format="csr"),
        b_ub=np.concatenate(rhs, axis=1).ravel(),
        A_eq=sp.block_diag(list(eq), format="csr"),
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
    ``|f_t,i| ≤ μ_eff,i f_n,i``, ``f_n,i ≥ f_min``, ``|F_i| ≤ f_max`` (MODEL.md §7);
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
        _frozen(feasible, bool), _frozen(status, str), _frozen(reason, str),
        _frozen(f_n), _frozen(f_t), _frozen(f_n[..., None] * n + f_t[..., None] * t),
        _frozen(np.where(feasible, np.sum(x**2, axis=1), np.nan)), _frozen(solver, str),
    )  # fmt: skip


# ---------------------------------------------------------------------------
# pre-selection
# ---------------------------------------------------------------------------


def preselect(points, normals, mu_eff, wrench=None, f_min: float = 0.0) -> Preselection:
    """Reject combinations that cannot be in equilibrium within the friction cones.

    Seed 003's pre-selection in the friction-cone form of MODEL.md §7. It is a
    necessary condition for :func:`distribute_forces` (``f_max`` is ignored), so
    it never rejects a combination that has a feasible distribution (for a zero
    load: with ``f_min > 0``, i.e. every pad pressing).

    - Zero load (``wrench`` None or zero): an internal force must press every
      contact (``f_n > 0``); the test is homogeneous, so it is exact for every
      ``f_min > 0`` when ``f_max = ∞``. For ``k = 2`` it is seed 004's two-contact
      test in closed form: the line between the contacts lies in both closed cones.
    - Otherwise ``−wrench`` must be in the cone spanned by the friction-cone edges
      with ``f_n ≥ f_min`` at every contact.

    The LPs of all combinations are one sparse phase-1 ``linprog`` (HiGHS) call.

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
    idx = np.flatnonzero(lp)
    if idx.size:
        scale = np.where(zero, 1.0, _force_scale(w, length, np.full(m, f_min)))
        lb = np.where(zero[:, None], 1.0, f_min / scale[:, None]) * np.ones((m, k))
        bad = _cone_lp(p[idx], n[idx], t[idx], length[idx], scale[idx], w[idx], mu[idx], lb[idx])
        bad = idx[bad > _LP_TOL]
        feasible[bad] = False
        reasons[bad] = np.where(
            zero[bad],
            "no internal force in the friction cones presses every contact",
            "no forces in the friction cones balance the load",
        )
    return Preselection(_frozen(feasible, bool), tuple(str(r) for r in reasons))


# ---------------------------------------------------------------------------
# contact loading
# ---------------------------------------------------------------------------


def contact_loading(law: ContactLaw, points, normals, rho, pad_radius, f_n, f_t) -> ContactLoading:
    """Penetrations, pad centres and straight approach paths for given contact forces.

    ``R = effective_radius(ρ, r)``; ``(δn, c) = law.penetration(R, f_n, f_t)``;
    pad centre ``y_cc = p + (r − δn) ν`` (MODEL.md §2, body frame). On Walton's
    linear loading path ``δt = c δn`` the pad moves relative to the object by
    ``δn (n + c t)`` (along ``u = (n + c t)/√(1 + c²)``) from the first-touch
    centre ``y_cc − δn (n + c t)``.

    Parameters
    ----------
    law : ContactLaw
        The contact law.
    points, normals : array_like, shape (k, 2)
        Contact points [m] and outward unit normals [-], body frame.
    rho : array_like, shape (k,)
        Radius of curvature of the object [m], ``> 0``; ``inf`` on flat edges.
    pad_radius : float or array_like, shape (k,)
        Pad radius r [m], ``> 0``.
    f_n, f_t : array_like, shape (k,)
        Normal force [N], ``> 0``, and tangential force [N] of each contact.

    Returns
    -------
    ContactLoading

    Notes
    -----
    On a flat edge the first-touch centre is at exactly zero overlap; on a curved
    feature the tangential part of the path leaves a gap ``≈ c² δn²/(2(ρ + r))``
    there, second order in δn.
    """
    owner = "contact_loading"
    p, nu = (a[0] for a in _geometry(owner, points, normals, batched=False))
    k = p.shape[0]
    rho_a = _array(owner, "rho", rho, ((k,),), "m")
    if np.any(np.isnan(rho_a)) or np.any(rho_a <= 0):
        raise ModelError(f"{owner}: rho must be > 0 or inf [m], got {rho!r}")
    r = _per_contact(owner, "pad_radius", pad_radius, 1, k, "m")[0]
    if np.any(r <= 0):
        raise ModelError(f"{owner}: pad_radius must be > 0 [m], got {pad_radius!r}")
    fn, ft = _array(owner, "f_n", f_n, ((k,),), "N"), _array(owner, "f_t", f_t, ((k,),), "N")
    if not (np.all(np.isfinite(fn)) and np.all(fn > 0) and np.all(np.isfinite(ft))):
        raise ModelError(
            f"{owner}: f_n must be finite and > 0, f_t finite [N], got {f_n!r}, {f_t!r}"
        )
    R = np.asarray(effective_radius(rho_a, r), dtype=float).reshape(k)
    dn, c = (np.asarray(v, dtype=float).reshape(k) for v in law.penetration(R, fn, ft))
    n, t, _ = _frame(p[None], nu[None])
    n, t = n[0], t[0]
    path = n + c[:, None] * t
    centres = p + (r - dn)[:, None] * nu
    try:
        bound = np.asarray(law.slope_bound(), dtype=float)
    except ModelError:  # state-dependent bound (HertzCoulomb)
        bound = np.asarray(law.slope_bound(R, dn), dtype=float)
    return ContactLoading(
        R=_frozen(R), dn=_frozen(dn), c=_frozen(c), dt=_frozen(c * dn),
        normals=_frozen(n), tangents=_frozen(t), pad_centres=_frozen(centres),
        approach=_frozen(path / np.sqrt(1.0 + c**2)[:, None]),
        start_centres=_frozen(centres - dn[:, None] * path),
        within_friction=_frozen(np.abs(c) <= bound * (1 + 1e-12), bool),
        positive_definite=_frozen(np.abs(c) < law.pd_slope_bound(), bool),
    )  # fmt: skip


# ---------------------------------------------------------------------------
# classical grasp quality
# ---------------------------------------------------------------------------


def primitive_wrenches(points, normals, mu, torque_scale: float | None = None) -> np.ndarray:
    """Wrenches of the friction-cone edges with unit normal force, shape (2k, 3).

    Row ``2i + j`` is ``(e, (p_i × e)/L)`` with ``e = n_i ± μ_i t_i`` (``+`` for
    ``j = 0``): the exact planar friction cone has two edges.

    Parameters
    ----------
    points, normals : array_like, shape (k, 2)
        Contact points [m] and outward unit normals [-], body frame.
    mu : float or array_like, shape (k,)
        Friction coefficients [-], ``>= 0``.
    torque_scale : float, optional
        Length L [m] dividing the torques; default ``max |p_i|``.
    """
    return _primitive("primitive_wrenches", points, normals, mu, torque_scale)[0]


def _primitive(owner, points, normals, mu, torque_scale):
    p, nu = _geometry(owner, points, normals, batched=False)
    k = p.shape[1]
    mu_a = _per_contact(owner, "mu", mu, 1, k, "-")[0]
    n, t, length = _frame(p, nu)
    if torque_scale is None:
        scale = float(length[0]) if length[0] > 1e-12 else 1.0
    elif not (math.isfinite(torque_scale) and torque_scale > 0):
        raise ModelError(f"{owner}: torque_scale must be finite and > 0 [m], got {torque_scale!r}")
    else:
        scale = float(torque_scale)
    e = np.stack([n[0] + mu_a[:, None] * t[0], n[0] - mu_a[:, None] * t[0]], 1).reshape(2 * k, 2)
    return np.column_stack([e, _cross(np.repeat(p[0], 2, axis=0), e) / scale]), scale


def force_closure(points, normals, mu) -> bool:
    """Force closure of a planar grasp with any number of contacts (wrench-space test).

    The primitive wrenches (:func:`primitive_wrenches`) positively span R³: they
    have rank 3 and a strictly positive combination of them vanishes (LP:
    maximise ``s`` s.t. ``Σ λ_j w_j = 0``, ``Σ λ_j = 1``, ``λ_j ≥ s``; closure iff
    ``s* > 1e-9``). Equivalently the origin is strictly inside their convex hull.

    Parameters
    ----------
    points, normals : array_like, shape (k, 2)
        Contact points [m] and outward unit normals [-], body frame.
    mu : float or array_like, shape (k,)
        Friction coefficients [-], ``>= 0``.
    """
    w, _ = _primitive("force_closure", points, normals, mu, None)
    if np.linalg.matrix_rank(w, tol=1e-10) < 3:
        return False
    nw = w.shape[0]
    a_eq = np.vstack([np.column_stack([w.T, np.zeros(3)]), np.r_[np.ones(nw), 0.0]])
    res = linprog(
        np.r_[np.zeros(nw), -1.0],
        A_ub=np.column_stack([-np.eye(nw), np.ones(nw)]),
        b_ub=np.zeros(nw),
        A_eq=a_eq,
        b_eq=np.array([0.0, 0.0, 0.0, 1.0]),
        bounds=[(0, None)] * nw + [(None, 1.0)],
        method="highs",
    )
    return bool(res.status == 0 and -res.fun > 1e-9)


def two_contact_force_closure(p1, n1, p2, n2, mu) -> bool:
    """Seed 004's two-contact test: the segment ``p1 p2`` lies strictly inside both cones.

    With ``u = (p2 − p1)/|p2 − p1|``: closure iff ``u`` is strictly inside the
    friction cone at ``p1`` and ``−u`` strictly inside the one at ``p2``, or the
    reverse (a grasp from inside). The cones are about ``n = −ν`` with half-angle
    ``atan μ``; frictionless two-contact grasps are never in closure.

    Parameters
    ----------
    p1, p2 : array_like, shape (2,)
        Contact points [m].
    n1, n2 : array_like, shape (2,)
        Outward unit normals ν [-].
    mu : float or array_like, shape (2,)
        Friction coefficients [-], ``>= 0``.
    """
    owner = "two_contact_force_closure"
    p = np.stack([_array(owner, "p1", p1, ((2,),), "m"), _array(owner, "p2", p2, ((2,),), "m")])
    nu = np.stack([_array(owner, "n1", n1, ((2,),), "-"), _array(owner, "n2", n2, ((2,),), "-")])
    p, nu = _geometry(owner, p, nu, batched=False)
    n, t, length = _frame(p, nu)
    mu_a = _per_contact(owner, "mu", mu, 1, 2, "-")
    apart = np.linalg.norm(p[0, 1] - p[0, 0]) > 1e-12 * length[0]
    return bool(apart and _line_in_cones(p, n, t, mu_a, strict=True)[0])


def ferrari_canny(points, normals, mu, torque_scale: float | None = None) -> float:
    """Ferrari–Canny L1 metric ε: the largest origin-centred ball in the wrench hull.

    The hull is ``conv`` of the primitive wrenches with unit normal force
    (:func:`primitive_wrenches`, the two exact edges of each planar cone): the L1
    grasp wrench space "sum of normal forces ≤ 1". Torques are divided by
    ``torque_scale`` (default ``max |p_i|``, the grasp's radius about the centre of
    mass; Dex-Net and GraspIt! choose this length differently, so compare with
    the same one). ε is the least distance from the origin to a facet
    (``scipy.spatial.ConvexHull``), and 0 when the origin is not strictly inside
    (no force closure) or the hull is not full-dimensional.

    Parameters
    ----------
    points, normals : array_like, shape (k, 2)
        Contact points [m] and outward unit normals [-], body frame.
    mu : float or array_like, shape (k,)
        Friction coefficients [-], ``>= 0``.
    torque_scale : float, optional
        Length L [m] dividing the torques.

    Returns
    -------
    float
        ε [-], in units of one unit normal force.
    """
    return _epsilon(_primitive("ferrari_canny", points, normals, mu, torque_scale)[0])


def _epsilon(w: np.ndarray) -> float:
    if w.shape[0] < 4 or np.linalg.matrix_rank(w[1:] - w[0], tol=1e-10) < 3:
        return 0.0
    try:
        offsets = ConvexHull(w).equations[:, -1]  # n·x + b ≤ 0 inside, |n| = 1
    except QhullError:
        return 0.0
    return float(-offsets.max()) if offsets.max() < -1e-12 else 0.0


def grasp_quality(points, normals, mu, torque_scale: float | None = None) -> GraspQuality:
    """Force closure (:func:`force_closure`) and ε (:func:`ferrari_canny`) together."""
    w, scale = _primitive("grasp_quality", points, normals, mu, torque_scale)
    return GraspQuality(force_closure(points, normals, mu), _epsilon(w), scale)
