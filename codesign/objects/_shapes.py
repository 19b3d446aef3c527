"""The shapes: :class:`Shape`, :class:`Circle`, :class:`Ellipse`,
:class:`SuperEllipse`, :class:`Polygon` and :class:`SplineShape` (private;
re-exported by :mod:`codesign.objects`).

Import convention::

    import codesign as cds
    from codesign.objects import Ellipse
"""

from __future__ import annotations

import math
import warnings
from abc import ABC, abstractmethod
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from codesign._util import positive
from codesign.errors import ModelError
from codesign.objects._boundary import Boundary, MassProperties, _classify
from codesign.objects._numerics import (
    _CORNER_TOL,
    ExcludedSamplesWarning,
    _as_points,
    _ccw,
    _Chain,
    _find_crossing,
    _graded_edges,
)

__all__ = ["Circle", "Ellipse", "Polygon", "Shape", "SplineShape", "SuperEllipse"]

# ----------------------------------------------------------------- shapes -----


class Shape(ABC):
    """A closed planar boundary: perimeter, area, arc-length evaluation, mass properties."""

    def __getstate__(self) -> dict:
        """Pickle only the defining fields; caches (which may hold closures) are rebuilt."""
        import dataclasses

        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}

    def __setstate__(self, state: dict) -> None:
        for key, value in state.items():
            object.__setattr__(self, key, value)

    @property
    @abstractmethod
    def name(self) -> str:
        """Short description, e.g. ``"ellipse(a=0.12 m, b=0.08 m)"``."""

    @property
    @abstractmethod
    def perimeter(self) -> float:
        """Perimeter [m]."""

    @abstractmethod
    def _moments(self) -> tuple[float, np.ndarray, float]:
        """Area [m²], first moments ∫∫(x, y) dA [m³], polar moment ∫∫(x²+y²) dA [m⁴]."""

    @abstractmethod
    def _evaluate(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Points, outward normals and signed curvature at fractions ``s`` in [0, 1)."""

    @property
    def area(self) -> float:
        """Enclosed area [m²]."""
        return self._moments()[0]

    def point_at(self, s) -> Boundary:
        """Evaluate the boundary at arc-length fractions ``s`` (vectorised).

        Parameters
        ----------
        s : float or array_like, shape (N,)
            Arc-length fractions [-], taken modulo 1 (counter-clockwise from the
            start point).

        Returns
        -------
        Boundary
            Positions, normals, curvature, rho, centres and kinds. Unlike
            :meth:`sample` it issues no warning for excluded samples.
        """
        try:
            arr = np.atleast_1d(np.asarray(s, dtype=float))
        except (TypeError, ValueError):
            raise ModelError(f"{self.name}: s must be numbers [-], got {s!r}") from None
        if arr.ndim != 1 or not np.all(np.isfinite(arr)):
            raise ModelError(f"{self.name}: s must be a finite 1-D array [-], got {s!r}")
        frac = np.mod(arr, 1.0)
        frac[frac >= 1.0] = 0.0
        pts, nrm, kap = self._evaluate(frac)
        return _classify(frac, pts, nrm, kap, self.name, self.perimeter)

    def sample(self, n: int) -> Boundary:
        """``n`` samples at the arc-length fractions ``s_j = j/n`` (uniform in arc length).

        Warns (:class:`ExcludedSamplesWarning`, once per call) with the counts when
        samples are concave or sharp corners; they are in :attr:`Boundary.excluded`.

        Parameters
        ----------
        n : int
            Number of samples, >= 3.

        Returns
        -------
        Boundary
            Samples from the shape's start point, counter-clockwise.

        Raises
        ------
        ModelError
            ``n`` is not an integer >= 3.
        """
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 3:
            raise ModelError(f"{self.name}: sample(n) needs an integer n >= 3, got {n!r}")
        boundary = self.point_at(np.arange(int(n)) / int(n))
        n_concave = int(np.sum(boundary.kind == "concave"))
        n_corner = int(np.sum(boundary.kind == "corner"))
        if n_concave or n_corner:
            warnings.warn(
                f"{self.name}: {n_concave} of {n} samples are concave and {n_corner} are sharp "
                "corners; they are excluded from the contact candidates (Boundary.excluded)",
                ExcludedSamplesWarning,
                stacklevel=2,
            )
        return boundary

    def mass_properties(self, density: float, thickness: float) -> MassProperties:
        """Mass, centroid and central inertia of a uniform prism of this shape.

        Parameters
        ----------
        density : float
            Mass density [kg/m³].
        thickness : float
            Extent normal to the plane [m].
        """
        rho = positive(self.name, "density", density, "kg/m^3")
        t = positive(self.name, "thickness", thickness, "m")
        area, first, polar = self._moments()
        c = np.asarray(first, dtype=float) / area
        return MassProperties(rho * t * area, c, rho * t * (polar - area * float(c @ c)))


@dataclass(frozen=True)
class Circle(Shape):
    """Circle of radius ``r`` [m] centred at the origin; starts at ``(r, 0)``."""

    r: float

    def __post_init__(self):
        object.__setattr__(self, "r", positive("Circle", "r", self.r, "m"))

    @property
    def name(self) -> str:
        return f"circle(r={self.r:g} m)"

    @property
    def perimeter(self) -> float:
        return 2.0 * math.pi * self.r

    def _moments(self):
        return math.pi * self.r**2, np.zeros(2), 0.5 * math.pi * self.r**4

    def _evaluate(self, s):
        nrm = np.stack([np.cos(2.0 * np.pi * s), np.sin(2.0 * np.pi * s)], axis=1)
        return self.r * nrm, nrm, np.full(s.shape, 1.0 / self.r)


class _QuadrantShape(Shape):
    """A shape symmetric about both axes: the first-quadrant arc, mirrored.

    The arc runs from the +x axis to the +y axis; fraction ``s`` falls in quadrant
    ``floor(4s)``, traversed backwards (and mirrored) in the odd quadrants.
    """

    @property
    @abstractmethod
    def _quadrant(self) -> _Chain: ...

    @abstractmethod
    def _geometry(self, piece, w) -> tuple[np.ndarray, np.ndarray, np.ndarray]: ...

    @property
    def perimeter(self) -> float:
        return 4.0 * self._quadrant.length

    def _moments(self):
        q = self._quadrant
        return 4.0 * q.area, np.zeros(2), 4.0 * q.polar

    def _evaluate(self, s):
        k = np.minimum(np.floor(4.0 * s).astype(int), 3)
        lam = 4.0 * s - k
        odd = k % 2 == 1
        pts, nrm, kap = self._geometry(
            *self._quadrant.locate(np.where(odd, 1.0 - lam, lam) * self._quadrant.length)
        )
        sign = np.stack([np.where((k == 1) | (k == 2), -1.0, 1.0), np.where(k >= 2, -1.0, 1.0)], 1)
        return pts * sign, nrm * sign, kap


@dataclass(frozen=True)
class Ellipse(_QuadrantShape):
    """Ellipse ``(x/a)² + (y/b)² = 1`` centred at the origin; starts at ``(a, 0)``.

    Parameters
    ----------
    a, b : float
        Semi-axes along x and y [m].
    """

    a: float
    b: float

    def __post_init__(self):
        object.__setattr__(self, "a", positive("Ellipse", "a", self.a, "m"))
        object.__setattr__(self, "b", positive("Ellipse", "b", self.b, "m"))

    @property
    def name(self) -> str:
        return f"ellipse(a={self.a:g} m, b={self.b:g} m)"

    @cached_property
    def _quadrant(self) -> _Chain:
        edges = _graded_edges(16)  # grading resolves the flat ends of a slender ellipse
        return _Chain(self._arc, np.zeros(len(edges) - 1, int), edges[:-1], edges[1:])

    def _arc(self, piece, w):
        t = 0.5 * np.pi * w  # t = parametric angle
        c, s = np.cos(t), np.sin(t)
        return (
            np.stack([self.a * c, self.b * s], 1),
            0.5 * np.pi * np.stack([-self.a * s, self.b * c], 1),
        )

    def _geometry(self, piece, w):
        t = 0.5 * np.pi * w
        c, s = np.cos(t), np.sin(t)
        g = np.stack([self.b * c, self.a * s], 1)  # ∝ gradient (x/a², y/b²)
        kap = self.a * self.b / ((self.a * s) ** 2 + (self.b * c) ** 2) ** 1.5
        return np.stack([self.a * c, self.b * s], 1), g / np.linalg.norm(g, axis=1)[:, None], kap


@dataclass(frozen=True)
class SuperEllipse(_QuadrantShape):
    """Superellipse (Lamé curve) ``|x/a|^p + |y/b|^p = 1``; starts at ``(a, 0)``.

    ``p = 2`` is the ellipse; ``p > 2`` is convex and squarish, with zero curvature
    (``"flat"``, ``ρ = ∞``) exactly at the four axis points; ``1 < p < 2`` is convex
    with infinite curvature (``"corner"``) at the axis points; ``p = 1`` is a rhombus
    and ``p < 1`` a concave star with cusps (``"corner"``) at the axis points.

    Parameters
    ----------
    a, b : float
        Semi-axes along x and y [m].
    p : float
        Exponent [-], in [0.05, 500] (the range where the quadrature is verified).
    """

    a: float
    b: float
    p: float

    def __post_init__(self):
        object.__setattr__(self, "a", positive("SuperEllipse", "a", self.a, "m"))
        object.__setattr__(self, "b", positive("SuperEllipse", "b", self.b, "m"))
        p = positive("SuperEllipse", "p", self.p, "-")
        if not 0.05 <= p <= 500.0:
            raise ModelError(f"SuperEllipse: p must be in [0.05, 500] (numerical range), got {p}")
        object.__setattr__(self, "p", p)

    @property
    def name(self) -> str:
        return f"superellipse(a={self.a:g} m, b={self.b:g} m, p={self.p:g})"

    @cached_property
    def _quadrant(self) -> _Chain:
        # Two graph pieces per quadrant, split at |x/a| = |y/b| (= 2^(-1/p)); the free
        # variable is chosen so that the slope stays bounded (y near the x axis when
        # p >= 1, x there when p < 1 because of the cusp).
        e = _graded_edges(16 + 2 * math.ceil(self.p + 1.0 / self.p))
        n = len(e) - 1
        return _Chain(
            self._arc,
            np.repeat([0, 1], n),
            np.tile(e[:-1], 2),
            np.tile(e[1:], 2),
        )

    @staticmethod
    def _graph(v, cv, cw, p):
        """``w(v) = cw (1 − (v/cv)^p)^(1/p)`` and ``dw/dv``."""
        base = np.clip(1.0 - (v / cv) ** p, 0.0, None)
        w = cw * base ** (1.0 / p)
        return w, -(cw / cv) * (v / cv) ** (p - 1.0) * base ** (1.0 / p - 1.0)

    def _arc(self, piece, u):
        a, b, p = self.a, self.b, self.p
        xm, ym = a * 2.0 ** (-1.0 / p), b * 2.0 ** (-1.0 / p)
        r, dr = np.empty((len(u), 2)), np.empty((len(u), 2))
        first = piece == 0
        ua, ub = u[first], u[~first]
        if p >= 1.0:
            y = ua * ym
            x, dxdy = self._graph(y, b, a, p)
            r[first], dr[first] = np.stack([x, y], 1), np.stack([dxdy * ym, np.full_like(y, ym)], 1)
            x = (1.0 - ub) * xm
            y, dydx = self._graph(x, a, b, p)
            r[~first] = np.stack([x, y], 1)
            dr[~first] = np.stack([np.full_like(x, -xm), -dydx * xm], 1)
        else:
            x = a - ua * (a - xm)
            y, dydx = self._graph(x, a, b, p)
            r[first] = np.stack([x, y], 1)
            dr[first] = np.stack([np.full_like(x, xm - a), (xm - a) * dydx], 1)
            y = b - (1.0 - ub) * (b - ym)
            x, dxdy = self._graph(y, b, a, p)
            r[~first] = np.stack([x, y], 1)
            dr[~first] = np.stack([dxdy * (b - ym), np.full_like(y, b - ym)], 1)
        return r, dr

    def _geometry(self, piece, u):
        a, b, p = self.a, self.b, self.p
        pts = self._arc(piece, u)[0]
        X, Y = np.clip(pts[:, 0] / a, 0.0, None), np.clip(pts[:, 1] / b, 0.0, None)
        on_x, on_y = Y == 0.0, X == 0.0
        Xm, Ym = np.where(on_y, 0.5, X), np.where(on_x, 0.5, Y)  # keep powers finite
        if p >= 1.0:  # normal ∝ ∇F = (X^(p-1)/a, Y^(p-1)/b)
            g = np.stack([Xm ** (p - 1.0) / a, Ym ** (p - 1.0) / b], 1)
        else:  # the same direction scaled by (XY)^(1-p)
            g = np.stack([Ym ** (1.0 - p) / a, Xm ** (1.0 - p) / b], 1)
        nrm = g / np.linalg.norm(g, axis=1)[:, None]
        # implicit-curve curvature with F_xy = 0 and X^p + Y^p = 1
        den = a * a * b * b * (Xm ** (2 * p - 2) / (a * a) + Ym ** (2 * p - 2) / (b * b)) ** 1.5
        kap = (p - 1.0) * Xm ** (p - 2.0) * Ym ** (p - 2.0) / den
        nrm[on_x], nrm[on_y] = (1.0, 0.0), (0.0, 1.0)
        if p > 2.0:
            axis_kappa = (0.0, 0.0)
        elif p == 2.0:
            axis_kappa = (a / b**2, b / a**2)
        else:
            axis_kappa = (np.inf, np.inf)
        kap[on_x], kap[on_y] = axis_kappa
        return pts, nrm, kap


@dataclass(frozen=True, eq=False)
class Polygon(Shape):
    """Simple polygon, optionally with its convex corners rounded.

    The vertices are normalised to counter-clockwise order (the first vertex is
    kept first). The boundary starts at the midpoint of the straight part of the
    first edge (vertex 0 → vertex 1), so a sample never starts on a corner. A
    sample that lands within 1e-12·perimeter of a sharp vertex gets the vertex:
    kind ``"corner"`` (convex, ρ = 0) or ``"concave"`` (reflex, curvature −inf),
    normal = bisector of the edge normals. For a regular polygon with M edges that
    happens only when 2M divides N; other samples on an edge are ``"flat"``.

    Parameters
    ----------
    vertices : array_like, shape (N, 2)
        Vertices in either orientation [m]; a repeated closing vertex is dropped.
    corner_radius : float
        Radius of the arcs that round every convex corner, tangent to both edges
        [m]; 0 keeps them sharp. Concave (reflex) corners stay sharp.
    """

    vertices: np.ndarray
    corner_radius: float = 0.0

    def __post_init__(self):
        pts = _as_points(self.vertices, "Polygon", "vertices")
        hit = _find_crossing(pts)
        if hit is not None:
            raise ModelError(
                f"Polygon: vertices are self-intersecting (edges {hit[0]} and {hit[1]})"
            )
        pts = _ccw(pts, "Polygon", "vertices")
        e_in, e_out = pts - np.roll(pts, 1, axis=0), np.roll(pts, -1, axis=0) - pts
        cross = e_in[:, 0] * e_out[:, 1] - e_in[:, 1] * e_out[:, 0]
        flat = np.abs(cross) <= 1e-12 * np.linalg.norm(e_in, axis=1) * np.linalg.norm(e_out, axis=1)
        if flat.any():
            i = int(np.flatnonzero(flat)[0])
            raise ModelError(
                f"Polygon: vertex {i} {pts[i].tolist()} is collinear with its neighbours "
                "(remove it)"
            )
        pts.setflags(write=False)
        object.__setattr__(self, "vertices", pts)
        if isinstance(self.corner_radius, bool) or not (
            isinstance(self.corner_radius, int | float | np.floating | np.integer)
            and math.isfinite(self.corner_radius)
            and self.corner_radius >= 0
        ):
            raise ModelError(
                f"Polygon: corner_radius must be finite and >= 0 [m], got {self.corner_radius!r}"
            )
        object.__setattr__(self, "corner_radius", float(self.corner_radius))
        layout = self._layout  # checks the radius against the edges
        if self.corner_radius > 0 and np.any(layout["turn"] < 0):
            dense = self.point_at(np.arange(64 * len(pts)) / (64 * len(pts))).points
            if _find_crossing(dense) is not None:
                raise ModelError(
                    f"Polygon: corner_radius={self.corner_radius} [m] makes the rounded "
                    "boundary self-intersect"
                )

    @classmethod
    def rectangle(cls, width: float, height: float, corner_radius: float = 0.0) -> Polygon:
        """Rectangle ``width × height`` [m] centred at the origin, first vertex bottom-left."""
        w = positive("Polygon.rectangle", "width", width, "m") / 2
        h = positive("Polygon.rectangle", "height", height, "m") / 2
        return cls(np.array([[-w, -h], [w, -h], [w, h], [-w, h]]), corner_radius)

    @property
    def name(self) -> str:
        return f"polygon({len(self.vertices)} vertices, corner_radius={self.corner_radius:g} m)"

    @cached_property
    def _layout(self) -> dict:
        v, r = self.vertices, self.corner_radius
        edge = np.roll(v, -1, axis=0) - v
        length = np.linalg.norm(edge, axis=1)
        u = edge / length[:, None]
        out = np.stack([u[:, 1], -u[:, 0]], 1)  # outward normal of each edge
        u_in = np.roll(u, 1, axis=0)
        turn = np.arctan2(
            u_in[:, 0] * u[:, 1] - u_in[:, 1] * u[:, 0], np.sum(u_in * u, axis=1)
        )  # turning angle at each vertex, > 0 convex
        rounded = (turn > 0) & (r > 0)
        tangent = np.where(rounded, r * np.tan(0.5 * turn), 0.0)
        need = tangent + np.roll(tangent, -1)
        if np.any(need > length * (1.0 + 1e-12)):
            i = int(np.argmax(need / length))
            j = (i + 1) % len(v)
            r_max = float(np.min(length[need > 0] / (need[need > 0] / r)))
            raise ModelError(
                f"Polygon: corner_radius={r} [m] is too large for edge {i} (vertex {i} → "
                f"vertex {j}, length {length[i]:.6g} m, the two arcs need {need[i]:.6g} m); "
                f"the largest corner_radius that fits is {r_max:.6g} m"
            )
        start = v + tangent[:, None] * u
        end = np.roll(v, -1, axis=0) - np.roll(tangent, -1)[:, None] * u
        mid = 0.5 * (start[0] + end[0])
        pieces, events, pos = [], [], 0.0  # piece = (kind, A, B, centre, radius, θ0, sweep)
        scale = float(np.sum(length))

        def line(p, q, i):
            nonlocal pos
            if np.linalg.norm(q - p) > 1e-14 * scale:
                pieces.append((0, p, q, out[i], np.inf, 0.0, 0.0))
                pos += float(np.linalg.norm(q - p))

        line(mid, end[0], 0)
        for i in [*range(1, len(v)), 0]:
            h = i - 1
            if rounded[i]:
                centre = end[h] - r * out[h]
                th0 = math.atan2(out[h, 1], out[h, 0])
                pieces.append((1, end[h], start[i], centre, r, th0, float(turn[i])))
                pos += r * float(turn[i])
            else:
                bis = out[h] + out[i]
                events.append((pos, v[i], bis / np.linalg.norm(bis), turn[i] > 0))
            line(start[i], end[i] if i else mid, i)
        kinds = np.array([p[0] for p in pieces])
        n_pan = np.where(kinds == 1, np.ceil(np.array([p[6] for p in pieces]) / (np.pi / 8)), 1)
        n_pan = n_pan.astype(int)
        w_edges = [np.linspace(0, 1, k + 1) for k in n_pan]
        layout = {
            "kind": kinds,
            "A": np.array([p[1] for p in pieces]),
            "B": np.array([p[2] for p in pieces]),
            "C": np.array([p[3] for p in pieces]),  # arcs: centre; lines: outward normal
            "R": np.array([p[4] for p in pieces]),
            "th0": np.array([p[5] for p in pieces]),
            "sweep": np.array([p[6] for p in pieces]),
            "event_pos": np.array([e[0] for e in events]),
            "event_pt": np.array([e[1] for e in events]).reshape(-1, 2),
            "event_nrm": np.array([e[2] for e in events]).reshape(-1, 2),
            "event_convex": np.array([e[3] for e in events], dtype=bool),
            "turn": turn,
        }
        layout["chain"] = _Chain(
            lambda piece, w: self._piece(layout, piece, w)[:2],
            np.repeat(np.arange(len(pieces)), n_pan),
            np.concatenate([e[:-1] for e in w_edges]),
            np.concatenate([e[1:] for e in w_edges]),
        )
        return layout

    @staticmethod
    def _piece(lay, piece, w):
        """Point, derivative, outward normal and curvature on piece ``piece`` at ``w``."""
        arc = (lay["kind"][piece] == 1)[:, None]
        th = lay["th0"][piece] + w * lay["sweep"][piece]
        radial = np.stack([np.cos(th), np.sin(th)], 1)
        tang = np.stack([-radial[:, 1], radial[:, 0]], 1)
        a, b, c, r = lay["A"][piece], lay["B"][piece], lay["C"][piece], lay["R"][piece]
        arc_r = np.where(np.isinf(r), 0.0, r)[:, None]
        pts = np.where(arc, c + arc_r * radial, a + w[:, None] * (b - a))
        dr = np.where(arc, arc_r * lay["sweep"][piece][:, None] * tang, b - a)
        with np.errstate(over="ignore"):  # a subnormal radius is a sharp corner
            return pts, dr, np.where(arc, radial, c), 1.0 / r

    @property
    def perimeter(self) -> float:
        return self._layout["chain"].length

    def _moments(self):
        chain = self._layout["chain"]
        return chain.area, chain.first, chain.polar

    def _evaluate(self, s):
        lay = self._layout
        sigma = s * self.perimeter
        pts, _, nrm, kap = self._piece(lay, *lay["chain"].locate(sigma))
        if len(lay["event_pos"]):
            d = np.abs(sigma[:, None] - lay["event_pos"][None, :])
            d = np.minimum(d, self.perimeter - d)
            j = np.argmin(d, axis=1)
            hit = d[np.arange(len(s)), j] <= _CORNER_TOL * self.perimeter
            j = j[hit]
            pts[hit], nrm[hit] = lay["event_pt"][j], lay["event_nrm"][j]
            kap[hit] = np.where(lay["event_convex"][j], np.inf, -np.inf)
        return pts, nrm, kap


@dataclass(frozen=True, eq=False, repr=False)
class SplineShape(Shape):
    """Closed periodic cubic spline through points, on a chord-length parameter.

    The interpolated points are normalised to counter-clockwise order (the first
    point is kept first); the boundary starts at the first point. Construct with
    :meth:`from_points` or :meth:`from_csv`.

    Parameters
    ----------
    points : array_like, shape (N, 2)
        Points on the contour [m], N >= 3; a repeated closing point is dropped.
    """

    points: np.ndarray

    def __post_init__(self):
        owner = "SplineShape"
        pts = _as_points(self.points, owner, "points")
        hit = _find_crossing(pts)
        if hit is not None:
            raise ModelError(
                f"{owner}: control polygon is self-intersecting (segments {hit[0]} and {hit[1]})"
            )
        given = pts
        pts = _ccw(pts, owner, "points")
        pts.setflags(write=False)
        object.__setattr__(self, "points", pts)
        tau = self._spline.x  # 8 segments per knot interval
        dense = self._spline((tau[:-1, None] + np.diff(tau)[:, None] * np.arange(8) / 8).ravel())
        hit = _find_crossing(dense)
        if hit is not None:
            n = len(pts)
            num = [0, *range(n - 1, 0, -1)] if pts is not given else list(range(n))
            (a, b), (c, d) = ((num[k // 8], num[(k // 8 + 1) % n]) for k in hit)
            raise ModelError(
                f"{owner}: the interpolating spline self-intersects (its overshoot crosses "
                f"itself) between points[{a}]-points[{b}] and points[{c}]-points[{d}]; "
                "add points or smooth the contour"
            )
        if self._moments()[0] <= 0.0:
            raise ModelError(f"{owner}: the spline encloses no positive area")

    def __repr__(self) -> str:
        return f"SplineShape(<{len(self.points)} points>)"

    @classmethod
    def from_points(cls, points) -> SplineShape:
        """Spline through ``points`` (N, 2) [m]."""
        return cls(points)

    @classmethod
    def from_csv(cls, path) -> SplineShape:
        """Spline through the points of a CSV file with two columns ``x, y`` [m].

        Commas or whitespace separate the columns; ``#`` starts a comment; one
        header line of two non-numeric names (e.g. ``x,y``) is allowed first.

        Raises
        ------
        ModelError
            The file cannot be read, a row is not two finite numbers (the message
            names the file and line) or the points are not a valid contour.
        """
        p = Path(path)
        try:
            text = p.read_text()
        except OSError as exc:
            raise ModelError(f"SplineShape.from_csv: cannot read {p}: {exc}") from None
        rows, header_ok = [], True
        for lineno, raw in enumerate(text.splitlines(), start=1):
            line = raw.split("#", 1)[0].strip()
            if not line:
                continue
            fields = [f.strip() for f in (line.split(",") if "," in line else line.split())]
            try:
                if len(fields) != 2:
                    raise ValueError
                xy = (float(fields[0]), float(fields[1]))
            except ValueError:
                if header_ok and len(fields) == 2 and all(f.isidentifier() for f in fields):
                    header_ok = False
                    continue
                raise ModelError(
                    f"{p}:{lineno}: expected two numbers x,y [m], got {raw.strip()!r}"
                ) from None
            header_ok = False
            if not all(map(math.isfinite, xy)):
                raise ModelError(f"{p}:{lineno}: coordinates must be finite, got {raw.strip()!r}")
            rows.append(xy)
        if not rows:
            raise ModelError(f"{p}: no data rows (expected two columns x,y [m])")
        try:
            return cls.from_points(np.array(rows))
        except ModelError as exc:
            raise ModelError(f"{p}: {exc}") from None

    @property
    def name(self) -> str:
        return f"spline({len(self.points)} points)"

    @cached_property
    def _spline(self):
        closed = np.concatenate([self.points, self.points[:1]])
        tau = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(closed, axis=0), axis=1))])
        from scipy.interpolate import CubicSpline  # here: only a spline outline needs it

        return CubicSpline(tau, closed, bc_type="periodic", axis=0)

    @cached_property
    def _chain(self) -> _Chain:
        tau = self._spline.x
        e = np.sort(np.concatenate([tau, 0.5 * (tau[:-1] + tau[1:])]))
        return _Chain(
            lambda piece, t: (self._spline(t), self._spline(t, 1)),
            np.zeros(len(e) - 1, int),
            e[:-1],
            e[1:],
        )

    @property
    def perimeter(self) -> float:
        return self._chain.length

    def _moments(self):
        c = self._chain
        return c.area, c.first, c.polar

    def _evaluate(self, s):
        _, t = self._chain.locate(s * self.perimeter)
        d1, d2 = self._spline(t, 1), self._spline(t, 2)
        speed = np.hypot(d1[:, 0], d1[:, 1])
        nrm = np.stack([d1[:, 1], -d1[:, 0]], 1) / speed[:, None]
        kap = (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / speed**3
        return self._spline(t), nrm, kap
