"""Stability thresholds of the natural-compliance paper's two-finger trapezoid over its lost
geometry.

The natural-compliance paper §V claims its aluminium trapezoid, held by two stationary fingers, is
"stable for φ < 12.68°" (φ: angle of each contact force to the contact normal).
The figure with the trapezoid's dimensions is lost, so the claim cannot be
reproduced (docs/theory/stability.rst and docs/theory/corrections.rst). This module sweeps the
unknowns instead: for each aspect ratio and contact height it sweeps φ and reports where the
stability criterion stops certifying and where the exact eigenvalues lose stability. The
exact boundary is not monotone in φ (docs/theory/stability.rst), so every sign change of the
decay rate is reported, not just the first one; nothing is bisected.

The grasp (:func:`trapezoid_grasp`): an isosceles trapezoid with horizontal
parallel sides, its centre of mass at the origin, held by two stationary pads
(the ``fixture`` topology, ``k = 2``) on its two slanted sides, with penetration
``δn`` at each contact and no gravity. Each contact is loaded along Walton's path
with force angle φ, ``tan φ = f_t/f_n`` (slope ``c = tan φ (2 − ν)/(2(1 − ν))``
for Hertz–Walton); the tangential forces are chosen mirror-symmetric, **both
pushing the object upward** (toward the narrow top), the way friction holds a
wedge that a pure squeeze pushes toward its wide base. The external wrench
balances whatever the contact forces leave over, so every φ is an equilibrium;
at φ equal to the sides' lean from the vertical the two contact forces are
horizontal and that wrench vanishes.

Import convention::

    import codesign as cds
    from codesign.app import thresholds

    curves = thresholds.study_threshold_curves(cds.study.load("studies/two_finger_trapezoid.toml"))
    curves.exact_threshold_deg        # (n_aspect, n_height) [deg]
    thresholds.plot_threshold_curves(curves)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

import gripper_topologies
from codesign import plots
from codesign._util import positive
from codesign.contact import ContactLaw
from codesign.errors import ModelError
from codesign.model import ContactGeometry, GraspModel, GraspPoint
from codesign.objects import Polygon
from codesign.stability import criterion, decay_rate

__all__ = [
    "SEED_001_THRESHOLD_DEG",
    "ThresholdCurves",
    "default_phis_deg",
    "plot_threshold_curves",
    "slope_for_angle",
    "study_threshold_curves",
    "threshold_curves",
    "trapezoid_grasp",
    "write_threshold_outputs",
]

SEED_001_THRESHOLD_DEG = 12.68  # the natural-compliance paper: "stable for φ < 12.68°" [deg]
_DEFAULT_DN = 1e-6  # the natural-compliance paper's printed penetration "δn = 1 µm" [m]


def slope_for_angle(law: ContactLaw, phi) -> np.ndarray:
    """Walton slope ``c`` whose loading path has force angle φ: ``law.force_ratio(c) = tan φ``.

    ``force_ratio`` is linear in ``c`` for the laws of :mod:`codesign.contact`
    (Hertz–Walton: ``tan φ = 2c(1 − ν)/(2 − ν)``), so ``c = tan φ / force_ratio(1)``.

    Parameters
    ----------
    law : ContactLaw
        Contact law.
    phi : float or array_like
        Force angle(s) to the normal [rad], in ``(-π/2, π/2)``.

    Returns
    -------
    ndarray
        Slopes ``c = δt/δn`` [-], the shape of ``phi``.
    """
    phi = np.asarray(phi, dtype=float)
    if not np.all(np.abs(phi) < np.pi / 2):
        raise ModelError(f"slope_for_angle: phi must be in (-pi/2, pi/2) [rad], got {phi}")
    unit = float(law.force_ratio(1.0))
    if not (math.isfinite(unit) and unit > 0):
        raise ModelError(f"slope_for_angle: law.force_ratio(1) must be > 0 [-], got {unit}")
    return np.tan(phi) / unit


def trapezoid_grasp(
    law: ContactLaw,
    width_bottom: float,
    width_top: float,
    height: float,
    contact_height: float,
    pad_radius: float,
    dn: float,
    phi: float,
    density: float,
    thickness: float,
) -> tuple[GraspModel, GraspPoint]:
    """An isosceles trapezoid held on its slanted sides by two stationary pads.

    The trapezoid has its bottom side (``width_bottom``) and top side
    (``width_top``) horizontal, its centre of mass at the origin and pose
    ``q* = 0``. Pad 1 touches the left side, pad 2 the right side, both at
    ``contact_height · height`` above the bottom, with penetration ``dn`` (flat
    edge: curvature 0). Both contacts are loaded with force angle φ, the
    tangential forces mirror-symmetric and both with a positive upward
    component for φ > 0 (see the module docstring). No gravity; the external
    wrench is the one that balances the contact forces at ``q*``.

    Parameters
    ----------
    law : ContactLaw
        Contact law (material and damping).
    width_bottom, width_top : float
        Lengths of the bottom and top sides [m], ``> 0`` and not equal.
    height : float
        Distance between them [m], ``> 0``.
    contact_height : float
        Height of the contacts above the bottom as a fraction of ``height`` [-],
        in ``(0, 1)``.
    pad_radius : float
        Radius of both pads [m], ``> 0``.
    dn : float
        Normal penetration at each contact [m], ``> 0``.
    phi : float
        Force angle to the contact normal [rad], ``tan φ = f_t/f_n``.
    density : float
        Object density [kg/m³], ``> 0``.
    thickness : float
        Object thickness normal to the plane [m], ``> 0``.

    Returns
    -------
    model : GraspModel
        Fixture model with two pads of radius ``pad_radius``.
    point : GraspPoint
        The grasp: ``dims`` are the pad centres ``(x1, y1, x2, y2)`` [m].

    Raises
    ------
    codesign.errors.ModelError
        A parameter out of range; the message names it and its value.
    """
    owner = "trapezoid_grasp"
    wb = positive(owner, "width_bottom", width_bottom, "m")
    wt = positive(owner, "width_top", width_top, "m")
    h = positive(owner, "height", height, "m")
    r = positive(owner, "pad_radius", pad_radius, "m")
    dn = positive(owner, "dn", dn, "m")
    if wb == wt:
        raise ModelError(f"{owner}: width_top must differ from width_bottom [m], got {wt}")
    if not 0.0 < float(contact_height) < 1.0:
        raise ModelError(f"{owner}: contact_height must be in (0, 1) [-], got {contact_height}")
    if dn >= r:
        raise ModelError(f"{owner}: dn must be < pad_radius {r} [m], got {dn}")
    model = GraspModel(gripper_topologies.load("fixture", k=2, pad_radius=r), law)
    point = _trapezoid_point(
        model, wb, wt, h, float(contact_height), r, dn, float(phi), density, thickness
    )
    return model, point


def _trapezoid_point(model, wb, wt, h, s, r, dn, phi, density, thickness) -> GraspPoint:
    """The :class:`GraspPoint` of :func:`trapezoid_grasp` for an existing fixture model."""
    point = _unbalanced_point(model, wb, wt, h, s, r, dn, density, thickness)
    point = replace(point, slopes=point.slopes * slope_for_angle(model.contact_law, phi))
    return replace(point, wrench=-model.equilibrium(point).object_residual)


def _unbalanced_point(model, wb, wt, h, s, r, dn, density, thickness) -> GraspPoint:
    """Trapezoid grasp with unit-sign slopes ``±1`` (times c gives angle φ) and no wrench.

    The slope signs make ``f_t t`` point upward at both contacts for ``c > 0``.
    """
    vertices = np.array([[-wb / 2, 0.0], [wb / 2, 0.0], [wt / 2, h], [-wt / 2, h]])
    props = Polygon(vertices).mass_properties(density, thickness)
    half = wb / 2 + (wt - wb) / 2 * s  # half width at the contact height [m]
    lean = (wb - wt) / 2  # horizontal run of a slanted side [m]
    length = math.hypot(lean, h)
    normals = np.array([[-h, lean], [h, lean]]) / length  # outward: left side, right side
    points = np.array([[-half, s * h], [half, s * h]]) - props.centroid
    geometry = ContactGeometry(points=points, normals=normals, curvature=np.zeros(2))
    pads = points + (r - dn) * normals  # y_cc = p + (r − δn) ν  (docs/theory/model.rst)
    # tangent t = Ĵ n with n = −ν into the object; sign(t_y) makes f_t t point upward
    tangents = -normals @ np.array([[0.0, -1.0], [1.0, 0.0]]).T
    return GraspPoint(
        q=np.zeros(3),
        dims=pads.ravel(),
        gains=np.zeros(0),
        geometry=geometry,
        slopes=np.sign(tangents[:, 1]),
        mass=props.mass,
        inertia=props.inertia,
    )


# ---------------------------------------------------------------------------
# threshold sweep
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class ThresholdCurves:
    """Criterion and exact stability thresholds of the trapezoid grasp over its geometry.

    The geometry is parametrised by the aspect ratio ``height / width_bottom``
    (``width_bottom`` and ``width_top`` fixed) and the contact height. A
    threshold is the first angle of the φ grid at which the grasp is no longer
    stable (certified); NaN if that never happens on the grid.

    Attributes
    ----------
    aspect_ratios : ndarray, shape (na,)
        ``height / width_bottom`` [-].
    contact_heights : ndarray, shape (nh,)
        Contact height above the bottom as a fraction of the height [-].
    phis_deg : ndarray, shape (nφ,)
        Swept force angles, increasing [deg].
    criterion_threshold_deg : ndarray, shape (na, nh)
        First φ at which the criterion (docs/theory/stability.rst) does not certify [deg].
    exact_threshold_deg : ndarray, shape (na, nh)
        First φ at which the exact decay rate is ``≤ 0`` [deg].
    sign_changes_deg : tuple of tuple of ndarray
        ``sign_changes_deg[a][h]``: every grid angle at which the stability of the
        exact decay rate differs from that at the previous grid angle [deg]
        (alternately losses and recoveries of stability if φ = phis_deg[0] is stable).
    decay_rate : ndarray, shape (na, nh, nφ)
        Exact decay rate ``σ = −max Re λ(A)`` [1/s].
    margin : ndarray, shape (na, nh, nφ)
        Criterion margin ``1 − (γ² + βγδ)/(αβ²)`` [-] (certified iff > 0).
    width_bottom, width_top : float
        Bottom and top side lengths [m].
    lean_deg : ndarray, shape (na,)
        Lean of the slanted sides from the vertical, ``atan((wb − wt)/(2 h))``
        [deg]: the φ at which the contact forces are horizontal.
    friction_angle_deg : float
        ``atan μ`` [deg]: beyond it the loading is outside the friction cone
        (the linear model is still evaluated there).
    """

    aspect_ratios: np.ndarray
    contact_heights: np.ndarray
    phis_deg: np.ndarray
    criterion_threshold_deg: np.ndarray
    exact_threshold_deg: np.ndarray
    sign_changes_deg: tuple[tuple[np.ndarray, ...], ...]
    decay_rate: np.ndarray
    margin: np.ndarray
    width_bottom: float
    width_top: float
    lean_deg: np.ndarray
    friction_angle_deg: float


def _linearize_slopes(model: GraspModel, point: GraspPoint, slopes: np.ndarray):
    """``D, Kp, Kd`` (each ``(N, n, n)``) and residuals ``Q(q*, 0)`` ``(N, n)`` of a slope sweep.

    One call of ``model.linearization.map(N)`` — the Function behind
    :meth:`GraspModel.linearize` — on ``point`` with its slopes replaced by each
    row of ``slopes`` (shape ``(N, k)``). The external wrench enters ``Q`` as a
    constant, so ``Kp`` and ``Kd`` do not depend on it and the residual of the
    unbalanced point is minus the wrench that makes each grasp an equilibrium.
    """
    if model.n_g:
        raise ModelError(f"_linearize_slopes: fixture models only, got n_g = {model.n_g}")
    n, N = model.n, slopes.shape[0]
    fun = model.linearization.map(N)
    tile = lambda v: np.tile(np.asarray(v, dtype=float).reshape(-1, 1), (1, N))  # noqa: E731
    inputs = {
        "q_star": tile(point.q),
        "dims": tile(point.dims),
        "gains": np.zeros((model.controller.n_gains, N)),
        "slopes": np.asarray(slopes, dtype=float).T,
        "tau_star": np.zeros((model.n_g, N)),
        "points": np.tile(point.geometry.points.T, (1, N)),
        "normals": np.tile(point.geometry.normals.T, (1, N)),
        "curvature": tile(point.geometry.curvature),
        "wrench": tile(point.wrench),
        "gravity": tile(point.gravity),
        "mass": np.full((1, N), point.mass),
        "inertia": np.full((1, N), point.inertia),
    }
    out = fun(**{name: ca.DM(value) for name, value in inputs.items()})

    def blocks(name):  # (n, N·n), horizontally stacked -> (N, n, n)
        return np.array(out[name]).reshape(n, N, n).transpose(1, 0, 2)

    return blocks("D"), blocks("Kp"), blocks("Kd"), np.array(out["residual"]).T


def _first(mask: np.ndarray, phis: np.ndarray) -> float:
    idx = np.flatnonzero(mask)
    return float(phis[idx[0]]) if idx.size else float("nan")


def threshold_curves(
    law: ContactLaw,
    aspect_ratios,
    contact_heights,
    phis_deg,
    *,
    width_bottom: float = 0.06,
    width_top: float = 0.04,
    pad_radius: float = 0.01,
    dn: float = _DEFAULT_DN,
    density: float = 2700.0,
    thickness: float = 0.01,
    stability_rtol: float = 1e-12,
) -> ThresholdCurves:
    """Sweep φ for every (aspect ratio, contact height) and locate the stability thresholds.

    For each geometry the grasp of :func:`trapezoid_grasp` is linearised once per
    φ (one mapped CasADi call per geometry) and the batched
    :func:`codesign.stability.criterion` and :func:`codesign.stability.decay_rate`
    are evaluated on the stack. Nothing is bisected: the exact boundary is not
    monotone in φ.

    Parameters
    ----------
    law : ContactLaw
        Contact law (material and damping).
    aspect_ratios : array_like, shape (na,)
        ``height / width_bottom`` [-], each ``> 0``.
    contact_heights : array_like, shape (nh,)
        Contact height above the bottom, fraction of the height [-], in ``(0, 1)``.
    phis_deg : array_like, shape (nφ,)
        Force angles to sweep [deg], strictly increasing, in ``[0, 90)``; a
        non-uniform grid (fine near 0, where the criterion fails) is fine.
    width_bottom, width_top : float, optional
        Bottom and top side lengths [m]; defaults 60 and 40 mm (the study's).
    pad_radius : float, optional
        Pad radius [m]; default 10 mm.
    dn : float, optional
        Normal penetration [m]; default 1 µm (the natural-compliance paper).
    density : float, optional
        [kg/m³]; default 2700 (aluminium).
    thickness : float, optional
        [m]; default 10 mm.
    stability_rtol : float, optional
        A decay rate counts as positive (stable) only if
        ``σ > stability_rtol · max|λ|`` [-], a relative tolerance for the
        eigenvalues' rounding (``max|λ|`` estimated as ``√‖D⁻¹Kp‖_F``). Default 1e-12.

    Returns
    -------
    ThresholdCurves

    Raises
    ------
    codesign.errors.ModelError
        On empty or out-of-range grids or parameters.
    """
    owner = "threshold_curves"
    ars = np.atleast_1d(np.asarray(aspect_ratios, dtype=float))
    heights = np.atleast_1d(np.asarray(contact_heights, dtype=float))
    phis = np.atleast_1d(np.asarray(phis_deg, dtype=float))
    if ars.ndim != 1 or ars.size == 0 or not np.all(np.isfinite(ars) & (ars > 0)):
        raise ModelError(f"{owner}: aspect_ratios must be a non-empty 1-D array > 0, got {ars}")
    if heights.ndim != 1 or heights.size == 0 or not np.all((heights > 0) & (heights < 1)):
        raise ModelError(f"{owner}: contact_heights must be in (0, 1) [-], got {heights}")
    if phis.ndim != 1 or phis.size < 2 or not np.all((phis >= 0) & (phis < 90)):
        raise ModelError(f"{owner}: phis_deg must hold >= 2 angles in [0, 90) [deg], got {phis}")
    if np.any(np.diff(phis) <= 0):
        raise ModelError(f"{owner}: phis_deg must be strictly increasing, got {phis}")
    if not stability_rtol >= 0:
        raise ModelError(f"{owner}: stability_rtol must be >= 0 [-], got {stability_rtol}")
    wb = positive(owner, "width_bottom", width_bottom, "m")
    wt = positive(owner, "width_top", width_top, "m")
    # validates every remaining parameter once, and builds the one model
    model, _ = trapezoid_grasp(
        law, wb, wt, ars[0] * wb, heights[0], pad_radius, dn, 0.0, density, thickness
    )
    phis_rad = np.deg2rad(phis)
    shape = (ars.size, heights.size)
    sigma = np.empty((*shape, phis.size))
    margin = np.empty((*shape, phis.size))
    crit_thr, exact_thr = np.full(shape, np.nan), np.full(shape, np.nan)
    changes = []
    for a, ar in enumerate(ars):
        row = []
        for h, s in enumerate(heights):
            base = _unbalanced_point(model, wb, wt, ar * wb, s, pad_radius, dn, density, thickness)
            slopes = base.slopes[None, :] * slope_for_angle(law, phis_rad)[:, None]
            D, Kp, Kd, _ = _linearize_slopes(model, base, slopes)
            crit = criterion(D, Kp, Kd)
            rate = decay_rate(D, Kp, Kd)
            # |λ|max ≈ √‖D⁻¹Kp‖: the scale of the eigenvalues' rounding [1/s]
            scale = np.sqrt(np.linalg.norm(np.linalg.solve(D, Kp), axis=(-2, -1)))
            stable = rate > stability_rtol * scale
            sigma[a, h], margin[a, h] = rate, crit.margin
            crit_thr[a, h] = _first(~np.asarray(crit.certified), phis)
            exact_thr[a, h] = _first(~stable, phis)
            row.append(phis[1:][stable[1:] != stable[:-1]].copy())
        changes.append(tuple(row))
    for arr in (ars, heights, phis, crit_thr, exact_thr, sigma, margin):
        arr.flags.writeable = False
    lean = np.rad2deg(np.arctan((wb - wt) / (2 * ars * wb)))
    lean.flags.writeable = False
    return ThresholdCurves(
        aspect_ratios=ars,
        contact_heights=heights,
        phis_deg=phis,
        criterion_threshold_deg=crit_thr,
        exact_threshold_deg=exact_thr,
        sign_changes_deg=tuple(changes),
        decay_rate=sigma,
        margin=margin,
        width_bottom=wb,
        width_top=wt,
        lean_deg=lean,
        friction_angle_deg=math.degrees(math.atan(law.mu)),
    )


# ---------------------------------------------------------------------------
# plot and study entry point
# ---------------------------------------------------------------------------


def plot_threshold_curves(curves: ThresholdCurves, ax=None):
    """:func:`codesign.plots.plot_threshold_curves`, the reference: the natural-compliance paper's.

    Parameters
    ----------
    curves : ThresholdCurves
        Output of :func:`threshold_curves`.
    ax : matplotlib.axes.Axes, optional
        Axes to draw in; a new figure if None.

    Returns
    -------
    matplotlib.figure.Figure
    """
    if not isinstance(curves, ThresholdCurves):
        raise ModelError(f"plot_threshold_curves: curves must be ThresholdCurves, got {curves!r}")
    return plots.plot_threshold_curves(curves, ax, reference_deg=SEED_001_THRESHOLD_DEG)


def _trapezoid_sides(vertices) -> tuple[float, float, float]:
    """``(width_bottom, width_top, height)`` [m] of an isosceles trapezoid's vertices."""
    v = np.asarray(vertices, dtype=float)
    if v.shape != (4, 2):
        raise ModelError(f"study_threshold_curves: object.vertices must be 4 points, got {v.shape}")
    y_lo, y_hi = v[:, 1].min(), v[:, 1].max()
    tol = 1e-9 * (np.ptp(v) or 1.0)
    lo, hi = v[np.abs(v[:, 1] - y_lo) <= tol], v[np.abs(v[:, 1] - y_hi) <= tol]
    if lo.shape[0] != 2 or hi.shape[0] != 2:
        raise ModelError(
            f"study_threshold_curves: object.vertices must have a horizontal bottom and top "
            f"side, got {v.tolist()}"
        )
    if abs(lo[:, 0].mean() - hi[:, 0].mean()) > tol:
        raise ModelError(
            f"study_threshold_curves: object.vertices must be an isosceles trapezoid, "
            f"got {v.tolist()}"
        )
    return float(np.ptp(lo[:, 0])), float(np.ptp(hi[:, 0])), float(y_hi - y_lo)


def default_phis_deg() -> np.ndarray:
    """Default φ grid [deg]: 0, then log-spaced 1e-4…0.1° (the criterion), then 0–40° by 0.02°."""
    return np.unique(
        np.concatenate([[0.0], np.geomspace(1e-4, 0.1, 31), np.linspace(0.0, 40.0, 2001)])
    )


def study_threshold_curves(
    study, aspect_ratios=None, contact_heights=(0.25, 0.5, 0.75), phis_deg=None
) -> ThresholdCurves:
    """Threshold curves of a trapezoid study (``studies/two_finger_trapezoid.toml``).

    Reads the contact law, the pad radius (``gripper.options.pad_radius``), the
    object's density and thickness and the trapezoid's bottom and top widths from
    the study; the penetration is the study's ``δn`` if it has one, else 1 µm
    (the natural-compliance paper). The height is what the sweep varies.

    Parameters
    ----------
    study : codesign.study.Study
        A loaded study whose object is an isosceles trapezoid polygon.
    aspect_ratios : array_like, optional
        ``height / width_bottom`` [-]; default 0.5…2.0 by 0.1 plus the study's own.
    contact_heights : array_like, optional
        Fractions of the height [-]; default (0.25, 0.5, 0.75).
    phis_deg : array_like, optional
        φ grid [deg]; default :func:`default_phis_deg`.

    Returns
    -------
    ThresholdCurves
    """
    obj = study.objects[0]
    if obj.shape != "polygon" or obj.vertices is None:
        raise ModelError(f"study_threshold_curves: object.shape must be a polygon, got {obj.shape}")
    if obj.density is None or obj.thickness is None:
        raise ModelError("study_threshold_curves: object.density and object.thickness are needed")
    wb, wt, h = _trapezoid_sides(obj.vertices)
    options = dict(study.gripper.options)
    if "pad_radius" not in options:
        raise ModelError("study_threshold_curves: gripper.options.pad_radius is needed [m]")
    dn = getattr(study.contact, "dn", None) or _DEFAULT_DN
    if aspect_ratios is None:
        aspect_ratios = np.unique(np.append(np.round(np.linspace(0.5, 2.0, 16), 12), h / wb))
    return threshold_curves(
        study.contact.build_law(),
        aspect_ratios,
        contact_heights,
        default_phis_deg() if phis_deg is None else phis_deg,
        width_bottom=wb,
        width_top=wt,
        pad_radius=float(options["pad_radius"]),
        dn=dn,
        density=float(obj.density),
        thickness=float(obj.thickness),
    )


def write_threshold_outputs(curves: ThresholdCurves, out_dir, name: str):
    """Write the threshold table (CSV) and the curves (PNG, PDF) to ``out_dir``.

    Returns
    -------
    tuple of (str, list of Path)
        A text table (aspect ratio, contact height, criterion and exact thresholds
        [deg], and a note where the grasp stays certified or stable on the whole
        grid, so that no threshold exists below its largest angle; the CSV leaves
        such a threshold empty) and the files written.
    """
    from pathlib import Path

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    top = float(curves.phis_deg[-1])

    def cell(value: float, what: str) -> tuple[str, str]:
        if math.isfinite(value):
            return f"{value:.6g}", ""
        return "", f"{what} on the whole grid (phi <= {top:.4g} deg): no threshold below it"

    rows = ["aspect_ratio [-],contact_height [-],criterion_threshold [deg],"
            "exact_threshold [deg],note"]  # fmt: skip
    for a, ratio in enumerate(curves.aspect_ratios):
        for h, height in enumerate(curves.contact_heights):
            crit, crit_note = cell(curves.criterion_threshold_deg[a, h], "certified")
            exact, exact_note = cell(curves.exact_threshold_deg[a, h], "stable")
            note = "; ".join(n for n in (crit_note, exact_note) if n)
            rows.append(f"{ratio:.4g},{height:.4g},{crit},{exact},{note}")
    csv = out / f"{name}_thresholds.csv"
    csv.write_text("\n".join(rows) + "\n")
    fig = plot_threshold_curves(curves)
    files = [csv]
    for ext in ("png", "pdf"):
        path = out / f"{name}_thresholds.{ext}"
        fig.savefig(path, dpi=150)
        files.append(path)
    table = "\n".join(r.replace(",", "  ").rstrip() for r in rows)
    return table, files
