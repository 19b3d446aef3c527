"""The co-design NLP with the contact positions as decision variables.

Algorithm 6.2's ``continuous`` mode (Riedel et al., 2010): each contact slides along a
stretch of the object's boundary — a :class:`ContactPatch` — and IPOPT chooses
where, together with everything the ordinary :class:`~codesign.nlp.CodesignNLP`
chooses (dimensions, joints, gains, penetrations, slopes).

A patch is a C² quintic Hermite curve ``p(t)``, ``t ∈ [0, 1]``, through ``M``
knots sampled from the shape itself, each carrying the shape's exact point,
first derivative (tangent × span) and second derivative (−κ ν × span²). The
contact's normal and curvature are the curve's own (``ν = rot(−90°) p′/|p′|``,
``κ = (p′ × p″)/|p′|³``), so the NLP sees a smooth boundary whose gradients in
``t`` are exact. The knots are parameters: the NLP is built once and solved for
any object and any stretch. Interpolation errors are ``O(h⁶)`` in position; the
solution is re-verified with the shape's *exact* geometry at the chosen
positions, never with the curve's.

Import convention::

    import codesign as cds
    from codesign.nlp import ContactPatch, ContactSearchNLP
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

from codesign._util import frozen
from codesign.errors import ModelError
from codesign.model import ContactGeometry
from codesign.nlp._codesign import CodesignNLP, ContactSymbols
from codesign.nlp._problem import CodesignResult, Combination, GraspProblem, NLPOptions

__all__ = ["ContactPatch", "ContactSearchNLP", "ContactSearchResult", "hermite_curve"]

_SMOOTH = ("curved", "flat")


@dataclass(frozen=True, eq=False)
class ContactPatch:
    """A stretch of the object's boundary along which one contact may slide.

    Parameters
    ----------
    shape : codesign.objects.Shape
        The object's boundary (its own frame).
    centroid : ndarray (2,)
        Centre of mass in the shape's frame [m]; the patch is in the body frame
        (origin at the centre of mass).
    s_start, s_end : float
        Arc-length fractions of the patch's ends, ``s_start < s_end`` (they may
        lie outside [0, 1): the boundary is periodic) [-].
    knots : int
        Number of interpolation knots M (>= 2).

    Attributes
    ----------
    points, normals : ndarray (M, 2)
        Knot points [m] (body frame) and outward unit normals.
    curvature : ndarray (M,)
        Signed curvature at the knots [1/m].
    span : float
        Arc length of the patch [m].
    """

    shape: object
    centroid: np.ndarray
    s_start: float
    s_end: float
    knots: int = 9

    def __post_init__(self):
        if isinstance(self.knots, bool) or not isinstance(self.knots, int) or self.knots < 2:
            raise ModelError(f"ContactPatch: knots must be an integer >= 2, got {self.knots!r}")
        if not (math.isfinite(self.s_start) and math.isfinite(self.s_end)):
            raise ModelError("ContactPatch: s_start and s_end must be finite [-]")
        if not 0 < self.s_end - self.s_start < 1:
            raise ModelError(
                f"ContactPatch: need 0 < s_end - s_start < 1, got [{self.s_start}, {self.s_end}]"
            )
        object.__setattr__(self, "centroid", frozen(np.reshape(self.centroid, 2)))
        b = self.shape.point_at(np.mod(np.linspace(self.s_start, self.s_end, self.knots), 1.0))
        bad = ~np.isin(b.kind, _SMOOTH)
        if np.any(bad):
            raise ModelError(
                f"ContactPatch: the stretch [{self.s_start:.6g}, {self.s_end:.6g}] contains"
                f" {', '.join(sorted(set(b.kind[bad].tolist())))} samples; a contact slides"
                " only along convex or flat boundary"
            )
        object.__setattr__(self, "points", frozen(b.points - self.centroid))
        object.__setattr__(self, "normals", frozen(b.normals))
        object.__setattr__(self, "curvature", frozen(b.curvature))
        object.__setattr__(self, "span", float(self.shape.perimeter * (self.s_end - self.s_start)))

    @classmethod
    def around(cls, shape, centroid, s: float, half_width: float, knots: int = 9,
               probe: int = 64) -> ContactPatch:  # fmt: skip
        """The widest patch within ``s ± half_width`` of smooth convex or flat boundary.

        Each side stops one probe step short of the first corner or concave sample
        met on a ``probe``-point grid.
        """
        if not 0 < half_width < 0.5:
            raise ModelError(
                f"ContactPatch.around: half_width must be in (0, 0.5) [-], got {half_width}"
            )
        steps = np.linspace(0.0, half_width, probe // 2 + 1)
        ends = []
        for sign in (-1.0, 1.0):
            kind = shape.point_at(np.mod(s + sign * steps, 1.0)).kind
            bad = np.flatnonzero(~np.isin(kind, _SMOOTH))
            if bad.size and bad[0] == 0:
                raise ModelError(f"ContactPatch.around: s = {s} is a {kind[0]} sample")
            reach = steps[-1] if not bad.size else steps[max(bad[0] - 1, 0)]
            ends.append(s + sign * reach)
        if not ends[1] > ends[0]:
            raise ModelError(f"ContactPatch.around: no smooth boundary around s = {s}")
        return cls(shape, centroid, float(ends[0]), float(ends[1]), knots)

    def s_at(self, t) -> np.ndarray:
        """Arc-length fractions in [0, 1) of patch positions ``t`` [-]."""
        return np.mod(self.s_start + np.asarray(t, dtype=float) * (self.s_end - self.s_start), 1.0)

    def t_of(self, s) -> np.ndarray:
        """Patch positions ``t`` of arc-length fractions ``s`` (nearest periodic copy) [-]."""
        length = self.s_end - self.s_start
        d = np.mod(np.asarray(s, dtype=float) - self.s_start + 0.5 * (1 - length), 1.0)
        return (d - 0.5 * (1 - length)) / length

    def exact(self, t) -> tuple[np.ndarray, np.ndarray, float]:
        """The shape's exact point [m], normal and curvature [1/m] at ``t`` (body frame)."""
        b = self.shape.point_at(np.atleast_1d(self.s_at(t)))
        return b.points[0] - self.centroid, b.normals[0], float(b.curvature[0])

    def parameters(self) -> np.ndarray:
        """Knot data as the NLP's parameters: points, first and second derivatives in t."""
        tangent = np.column_stack([-self.normals[:, 1], self.normals[:, 0]])  # CCW boundary
        d1 = self.span * tangent
        d2 = -(self.span**2) * self.curvature[:, None] * self.normals
        return np.concatenate([self.points.T.ravel(order="F"), d1.T.ravel(order="F"),
                               d2.T.ravel(order="F")])  # fmt: skip


def hermite_curve(knots: int) -> ca.Function:
    """C² quintic Hermite interpolation through ``knots`` uniform knots of [0, 1].

    Returns a named CasADi Function ``patch_curve(t, points, d1, d2) -> (point,
    d_point, dd_point)``: knot values ``(2, M)`` of p, dp/dt and d²p/dt², and the
    curve's point and first two derivatives at ``t`` (derivatives by AD).
    """
    if knots < 2:
        raise ModelError(f"hermite_curve: need at least 2 knots, got {knots}")
    t = ca.SX.sym("t")
    P, D1, D2 = (ca.SX.sym(name, 2, knots) for name in ("points", "d1", "d2"))
    h = 1.0 / (knots - 1)
    point = ca.SX.zeros(2)
    for j in range(knots - 1):
        tau = (t - j * h) / h
        t3, t4, t5 = tau**3, tau**4, tau**5
        h0 = 1 - 10 * t3 + 15 * t4 - 6 * t5
        h1 = tau - 6 * t3 + 8 * t4 - 3 * t5
        h2 = 0.5 * tau**2 - 1.5 * t3 + 1.5 * t4 - 0.5 * t5
        h3 = 0.5 * t3 - t4 + 0.5 * t5
        h4 = -4 * t3 + 7 * t4 - 3 * t5
        h5 = 10 * t3 - 15 * t4 + 6 * t5
        piece = (h0 * P[:, j] + h1 * h * D1[:, j] + h2 * h**2 * D2[:, j]
                 + h3 * h**2 * D2[:, j + 1] + h4 * h * D1[:, j + 1] + h5 * P[:, j + 1])  # fmt: skip
        lower = -math.inf if j == 0 else j * h  # the end pieces extrapolate
        upper = math.inf if j == knots - 2 else (j + 1) * h
        inside = ca.logic_and(t >= lower, t < upper)
        point += ca.if_else(inside, piece, ca.SX.zeros(2))
    d_point = ca.jacobian(point, t)
    dd_point = ca.jacobian(d_point, t)
    return ca.Function("patch_curve", [t, P, D1, D2], [point, d_point, dd_point],
                       ["t", "points", "d1", "d2"], ["point", "d_point", "dd_point"])  # fmt: skip


@dataclass(frozen=True)
class ContactSearchResult:
    """Outcome of :meth:`ContactSearchNLP.solve`.

    Parameters
    ----------
    result : CodesignResult
        Verified with the shape's exact geometry at the chosen positions.
    s : ndarray (k,)
        Arc-length fractions of the contacts in [0, 1) [-].
    t : ndarray (k,)
        Positions within the patches [-].
    at_edge : ndarray of bool (k,)
        The contact stopped at an end of its patch (a wider patch may do better).
    """

    result: CodesignResult
    s: np.ndarray
    t: np.ndarray
    at_edge: np.ndarray


class ContactSearchNLP(CodesignNLP):
    """:class:`CodesignNLP` whose contact positions along the boundary are variables.

    Parameters
    ----------
    problem : GraspProblem
    options : NLPOptions
    knots : int
        Knots per :class:`ContactPatch` (every patch passed to :meth:`solve` must
        have this many).
    """

    def __init__(self, problem: GraspProblem, options: NLPOptions, knots: int = 9):
        if isinstance(knots, bool) or not isinstance(knots, int) or knots < 2:
            raise ModelError(f"ContactSearchNLP: knots must be an integer >= 2, got {knots!r}")
        self.knots = knots
        self.curve = hermite_curve(knots)
        super().__init__(problem, options)

    def _ipopt_defaults(self) -> dict:
        """Exact Hessian and adaptive barrier: with L-BFGS the sliding contacts wander
        (measured: iteration limit on most starts, against 47–135 iterations)."""
        return {**super()._ipopt_defaults(), "hessian_approximation": "exact",
                "mu_strategy": "adaptive"}  # fmt: skip

    def _contact_geometry(self, k: int) -> ContactSymbols:
        m = self.knots
        t = ca.SX.sym("t", k)  # contact positions within their patches [-]
        knot_p = [ca.SX.sym(f"patch{i}", 6 * m) for i in range(k)]  # points, d1, d2
        points, normals, curvature = [], [], []
        for i in range(k):
            P = ca.reshape(knot_p[i][: 2 * m], 2, m)
            D1 = ca.reshape(knot_p[i][2 * m : 4 * m], 2, m)
            D2 = ca.reshape(knot_p[i][4 * m :], 2, m)
            out = self.curve(t=t[i], points=P, d1=D1, d2=D2)
            d1, d2 = out["d_point"], out["dd_point"]
            speed = ca.norm_2(d1)
            points.append(out["point"])
            normals.append(ca.vertcat(d1[1], -d1[0]) / speed)  # outward for a CCW boundary
            curvature.append((d1[0] * d2[1] - d1[1] * d2[0]) / speed**3)
        return ContactSymbols(ca.horzcat(*points), ca.horzcat(*normals), ca.vertcat(*curvature),
                              ca.vertcat(*knot_p), t, ())  # fmt: skip

    def solve(self, comb: Combination, patches, dims_lower=None, dims_upper=None, *, t0=None,
              dims0=None, q_g0=None, gains0=None,
              fixed_gains=None) -> ContactSearchResult:  # fmt: skip
        """Solve with contact ``i`` free along ``patches[i]``.

        Parameters
        ----------
        comb : Combination
            Object, loads and outline; its geometry (the contacts at ``t0``), ``dn``
            and ``slopes`` are the initial guess.
        patches : sequence of ContactPatch (k,)
        dims_lower, dims_upper, dims0, q_g0, gains0, fixed_gains
            As in :meth:`CodesignNLP.solve`.
        t0 : array_like (k,), optional
            Initial positions in the patches (default: where ``comb``'s contacts lie).
        """
        model = self.problem.model
        patches = tuple(patches)
        if len(patches) != model.k:
            raise ModelError(f"ContactSearchNLP: need {model.k} patches, got {len(patches)}")
        for i, patch in enumerate(patches):
            if patch.knots != self.knots:
                raise ModelError(f"ContactSearchNLP: patch {i} has {patch.knots} knots,"
                                 f" the NLP was built for {self.knots}")  # fmt: skip
        if t0 is None:
            t0 = [_nearest_t(patch, p) for patch, p in zip(patches, comb.geometry.points,
                                                            strict=True)]  # fmt: skip
        t0 = np.clip(np.asarray(t0, dtype=float), 0.0, 1.0)
        start = replace(comb, geometry=_exact_geometry(patches, t0))
        knot_data = np.concatenate([patch.parameters() for patch in patches])
        inputs = self.solver_inputs(start, dims_lower, dims_upper, dims0=dims0, q_g0=q_g0,
                                    gains0=gains0, fixed_gains=fixed_gains,
                                    contact_parameters=knot_data)  # fmt: skip
        lay = self.layout
        inputs.lbx[lay.contact], inputs.ubx[lay.contact] = 0.0, 1.0  # stay on the patch
        inputs.x0[lay.contact] = t0
        x, converged, status, iterations, elapsed, objective = self._run(inputs)
        t = np.clip(x[lay.contact], 0.0, 1.0)
        exact = replace(comb, geometry=_exact_geometry(patches, t))
        result = self._result(exact, x, converged, status, iterations, elapsed, objective)
        s = np.array([patch.s_at(ti) for patch, ti in zip(patches, t, strict=True)])
        return ContactSearchResult(result, frozen(s), frozen(t),
                                   np.array((t < 1e-6) | (t > 1 - 1e-6)))  # fmt: skip


def _exact_geometry(patches, t) -> ContactGeometry:
    rows = [patch.exact(ti) for patch, ti in zip(patches, t, strict=True)]
    return ContactGeometry(np.array([r[0] for r in rows]), np.array([r[1] for r in rows]),
                           np.array([r[2] for r in rows]))  # fmt: skip


def _nearest_t(patch: ContactPatch, point) -> float:
    """The knot-grid position nearest to a body-frame point, refined on a fine grid."""
    fine = np.linspace(0.0, 1.0, 8 * (patch.knots - 1) + 1)
    b = patch.shape.point_at(patch.s_at(fine))
    d = np.linalg.norm(b.points - patch.centroid - np.asarray(point, float), axis=1)
    return float(fine[int(np.argmin(d))])
