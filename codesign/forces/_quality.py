"""Contact loading and classical grasp quality: closure, Ferrari–Canny ε (private;
re-exported by :mod:`codesign.forces`).

Import convention::

    import codesign as cds
    from codesign.forces import contact_loading, grasp_quality
"""

from __future__ import annotations

import math

import numpy as np

from codesign._util import cross, frozen
from codesign.contact import ContactLaw, effective_radius
from codesign.errors import ModelError
from codesign.forces._types import (
    ContactLoading,
    GraspQuality,
    _array,
    _frame,
    _geometry,
    _line_in_cones,
    _per_contact,
)

# ---------------------------------------------------------------------------
# contact loading
# ---------------------------------------------------------------------------


def contact_loading(law: ContactLaw, points, normals, rho, pad_radius, f_n, f_t) -> ContactLoading:
    """Penetrations, pad centres and straight approach paths for given contact forces.

    ``R = effective_radius(ρ, r)``; ``(δn, c) = law.penetration(R, f_n, f_t)``;
    pad centre ``y_cc = p + (r − δn) ν`` (docs/theory/model.rst, body frame). On Walton's
    linear loading path ``δt = c δn`` the pad moves relative to the object by
    ``δn (n + c t)`` (along ``u = (n + c t)/√(1 + c²)``) from the first-touch
    centre ``y_cc − δn (n + c t)``.

    Parameters
    ----------
    law : ContactLaw
        The contact law.
    points, normals : array_like, shape (k, 2) or (m, k, 2)
        Contact points [m] and outward unit normals [-], body frame (a batch of
        m combinations with a leading axis).
    rho : array_like, shape (k,) or (m, k)
        Radius of curvature of the object [m], ``> 0``; ``inf`` on flat edges.
    pad_radius : float or array_like, shape (k,) or (m, k)
        Pad radius r [m], ``> 0``.
    f_n, f_t : array_like, shape (k,) or (m, k)
        Normal force [N], ``> 0``, and tangential force [N] of each contact.

    Returns
    -------
    ContactLoading
        Fields with the leading axis m for a batch.

    Notes
    -----
    On a flat edge the first-touch centre is at exactly zero overlap; on a curved
    feature the tangential part of the path leaves a gap ``≈ c² δn²/(2(ρ + r))``
    there, second order in δn.
    """
    owner = "contact_loading"
    batched = np.ndim(points) == 3
    p, nu = _geometry(owner, points, normals, batched=batched)
    m, k = p.shape[:2]
    shape = (m, k)
    rho_a = _array(owner, "rho", rho, ((m, k),) if batched else ((k,),), "m").reshape(shape)
    if np.any(np.isnan(rho_a)) or np.any(rho_a <= 0):
        raise ModelError(f"{owner}: rho must be > 0 or inf [m], got {rho!r}")
    r = _per_contact(owner, "pad_radius", pad_radius, m, k, "m")
    if np.any(r <= 0):
        raise ModelError(f"{owner}: pad_radius must be > 0 [m], got {pad_radius!r}")
    forces_shape = ((m, k),) if batched else ((k,),)
    fn = _array(owner, "f_n", f_n, forces_shape, "N").reshape(shape)
    ft = _array(owner, "f_t", f_t, forces_shape, "N").reshape(shape)
    if not (np.all(np.isfinite(fn)) and np.all(fn > 0) and np.all(np.isfinite(ft))):
        raise ModelError(
            f"{owner}: f_n must be finite and > 0, f_t finite [N], got {f_n!r}, {f_t!r}"
        )
    R = np.asarray(effective_radius(rho_a, r), dtype=float).reshape(shape)
    dn, c = (np.asarray(v, dtype=float).reshape(shape) for v in law.penetration(R, fn, ft))
    n, t, _ = _frame(p, nu)
    path = n + c[..., None] * t
    centres = p + (r - dn)[..., None] * nu
    try:
        bound = np.asarray(law.slope_bound(), dtype=float)
    except ModelError:  # state-dependent bound (HertzCoulomb)
        bound = np.asarray(law.slope_bound(R, dn), dtype=float)

    def out(a, dtype=float):
        return frozen(a if batched else a[0], dtype)

    return ContactLoading(
        R=out(R), dn=out(dn), c=out(c), dt=out(c * dn),
        normals=out(n), tangents=out(t), pad_centres=out(centres),
        approach=out(path / np.sqrt(1.0 + c**2)[..., None]),
        start_centres=out(centres - dn[..., None] * path),
        within_friction=out(np.abs(c) <= bound * (1 + 1e-12), bool),
        positive_definite=out(np.abs(c) < law.pd_slope_bound(), bool),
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
    return np.column_stack([e, cross(np.repeat(p[0], 2, axis=0), e) / scale]), scale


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
    from scipy.optimize import linprog  # here: a worker that solves no LP never loads it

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
    """Bloss's (1993) two-contact test: the segment ``p1 p2`` lies strictly inside both cones.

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
    from scipy.spatial import ConvexHull, QhullError  # here: only ε needs it

    try:
        offsets = ConvexHull(w).equations[:, -1]  # n·x + b ≤ 0 inside, |n| = 1
    except QhullError:
        return 0.0
    return float(-offsets.max()) if offsets.max() < -1e-12 else 0.0


def grasp_quality(points, normals, mu, torque_scale: float | None = None) -> GraspQuality:
    """Force closure (:func:`force_closure`) and ε (:func:`ferrari_canny`) together."""
    w, scale = _primitive("grasp_quality", points, normals, mu, torque_scale)
    return GraspQuality(force_closure(points, normals, mu), _epsilon(w), scale)
