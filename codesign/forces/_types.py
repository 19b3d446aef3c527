"""Constants, result dataclasses and input checks of the force stage (private;
re-exported by :mod:`codesign.forces`).

Import convention::

    import codesign as cds
    from codesign.forces import ForceDistribution, Preselection
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from codesign._util import frozen
from codesign.errors import ModelError

_KKT_TOL = 1e-9  # relative KKT residual accepted from the QP solver
_SOC_TOL = 1e-9  # relative excess of |F_i| over f_max accepted as rounding
_LP_TOL = 1e-7  # phase-1 slack (units of the force scale) below which an LP is feasible
_LP_CUTS = 9  # tangent cuts of |F| ≤ f_max across each cone in the outer LP
_CHUNKS = (128, 16)  # sizes of the mapped QP solvers (the last chunk is padded)
REASON_FEASIBLE = "feasible"
REASON_FMIN_FMAX = "f_min > f_max"
REASON_CONES = "friction cones cannot balance the load with f_n >= f_min"
REASON_FMAX = "exceeds f_max: no balancing forces within |F_i| <= f_max"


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
        What decided: ``"closed_form"`` (two contacts), ``"daqp"`` (the QP),
        ``"ipopt"`` (the exact cone problem), ``"lstsq"`` (one contact),
        ``"linprog"`` (an LP infeasibility certificate) or ``""``.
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
            frozen(self.f_n[j]), frozen(self.f_t[j]), frozen(self.forces[j]),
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
        ``y_cc = p + (r − δn) ν`` [m] (docs/theory/model.rst).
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
    """Bloss (1993) for k = 2: the contact line lies in both friction cones (either orientation)."""
    d = p[:, 1] - p[:, 0]
    dist = np.linalg.norm(d, axis=1)
    u = d / np.where(dist > 0, dist, 1.0)[:, None]

    def inside(direction, i):
        un, ut = np.sum(direction * n[:, i], 1), np.abs(np.sum(direction * t[:, i], 1))
        return (un > 0) & ((ut < mu[:, i] * un) if strict else (ut <= mu[:, i] * un + 1e-9))

    return (dist > 0) & ((inside(u, 0) & inside(-u, 1)) | (inside(-u, 0) & inside(u, 1)))
