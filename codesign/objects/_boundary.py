"""Results: :class:`Boundary` (with the sample classifier), :func:`transform` and
:class:`MassProperties` (private; re-exported by :mod:`codesign.objects`).

Import convention::

    import codesign as cds
    from codesign.objects import Ellipse
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from codesign._util import positive, rotation
from codesign.errors import ModelError
from codesign.objects._numerics import _FLAT_TOL, KINDS, _shaped

__all__ = ["Boundary", "MassProperties", "transform"]


def _classify(s, pts, nrm, kap, name: str, perimeter: float) -> Boundary:
    kap = np.array(kap, dtype=float)
    flat = np.isfinite(kap) & (np.abs(kap) * perimeter <= _FLAT_TOL)
    kap[flat] = 0.0
    kind = np.full(kap.shape, "curved", dtype="<U7")
    kind[kap < 0] = "concave"
    kind[flat] = "flat"
    kind[kap == np.inf] = "corner"
    smooth = np.isfinite(kap) & ~flat
    rho = np.full(kap.shape, np.inf)
    rho[smooth] = 1.0 / np.abs(kap[smooth])
    rho[np.isinf(kap)] = 0.0
    centres = np.full(pts.shape, np.nan)
    centres[smooth] = pts[smooth] - nrm[smooth] / kap[smooth, None]  # p − ν/κ (signed)
    centres[np.isinf(kap)] = pts[np.isinf(kap)]
    return Boundary(s, pts, nrm, kap, rho, centres, kind, shape_name=name)


# ---------------------------------------------------------------- results -----


@dataclass(frozen=True, eq=False)
class Boundary:
    """Boundary samples of a shape, in the body frame (or the world, see :meth:`in_world`).

    All arrays are read-only copies.

    Parameters
    ----------
    s : ndarray, shape (N,)
        Arc-length fractions in [0, 1), counter-clockwise from the shape's start point [-].
    points : ndarray, shape (N, 2)
        Boundary points [m].
    normals : ndarray, shape (N, 2)
        Outward unit normals ν [-].
    curvature : ndarray, shape (N,)
        Signed curvature [1/m]: > 0 convex, 0 flat, < 0 concave, ±inf at sharp vertices.
    rho : ndarray, shape (N,)
        Radius of curvature ``|1/curvature|`` [m]; ``inf`` on flat edges, 0 at vertices.
    centres : ndarray, shape (N, 2)
        Centres of curvature ``p − ν/curvature`` [m] (``p − ρν`` when convex, outside
        the body when concave); ``NaN`` rows on flat samples; the point at vertices.
    kind : ndarray of str, shape (N,)
        One of :data:`KINDS` per sample.
    shape_name : str
        Description of the shape the samples come from.
    frame : {"body", "world"}
        Frame of ``points``, ``normals`` and ``centres``.
    """

    s: np.ndarray
    points: np.ndarray
    normals: np.ndarray
    curvature: np.ndarray
    rho: np.ndarray
    centres: np.ndarray
    kind: np.ndarray
    shape_name: str = ""
    frame: str = "body"

    def __post_init__(self):
        n = np.asarray(self.s).reshape(-1).shape[0]
        owner = "Boundary"
        object.__setattr__(self, "s", _shaped(self.s, (n,), owner, "s"))
        for name in ("points", "normals", "centres"):
            object.__setattr__(self, name, _shaped(getattr(self, name), (n, 2), owner, name))
        for name in ("curvature", "rho"):
            object.__setattr__(self, name, _shaped(getattr(self, name), (n,), owner, name))
        kind = _shaped(self.kind, (n,), owner, "kind", dtype="<U7")
        unknown = sorted(set(kind.tolist()) - set(KINDS))
        if unknown:
            raise ModelError(f"Boundary: kind must be one of {KINDS}, got {unknown}")
        object.__setattr__(self, "kind", kind)
        if self.frame not in ("body", "world"):
            raise ModelError(f"Boundary: frame must be 'body' or 'world', got {self.frame!r}")

    @property
    def n(self) -> int:
        """Number of samples."""
        return self.s.shape[0]

    @property
    def tangents(self) -> np.ndarray:
        """Unit tangents ``Ĵν`` in the direction of increasing ``s`` (counter-clockwise)."""
        return np.stack([-self.normals[:, 1], self.normals[:, 0]], axis=1)

    @property
    def candidates(self) -> np.ndarray:
        """Indices of the samples usable as contacts (kind ``"curved"`` or ``"flat"``)."""
        return np.flatnonzero(np.isin(self.kind, ("curved", "flat")))

    @property
    def excluded(self) -> tuple[tuple[int, str], ...]:
        """``(index, reason)`` of every sample that is not a candidate."""
        out = []
        for i in np.flatnonzero(np.isin(self.kind, ("concave", "corner"))):
            k = float(self.curvature[i])
            if self.kind[i] == "corner":
                reason = "sharp corner or curvature singularity (rho = 0)"
            elif math.isinf(k):
                reason = "concave corner (reflex vertex)"
            else:
                reason = f"concave (curvature {k:.6g} [1/m])"
            out.append((int(i), reason))
        return tuple(out)

    def take(self, indices) -> Boundary:
        """The samples ``indices`` (e.g. :attr:`candidates`) as a new boundary."""
        idx = np.asarray(indices, dtype=int).reshape(-1)
        if idx.size and (idx.min() < -self.n or idx.max() >= self.n):
            raise ModelError(f"Boundary.take: indices must be in [0, {self.n}), got {idx}")
        return Boundary(
            self.s[idx],
            self.points[idx],
            self.normals[idx],
            self.curvature[idx],
            self.rho[idx],
            self.centres[idx],
            self.kind[idx],
            self.shape_name,
            self.frame,
        )

    def in_world(self, pose, origin=(0.0, 0.0)) -> Boundary:
        """Map the samples to the world with the body pose ``(dx, dy, θ)``.

        ``p_world = R(θ) (p − origin) + (dx, dy)``; normals rotate with ``R(θ)``.

        Parameters
        ----------
        pose : array_like, shape (3,)
            ``(dx [m], dy [m], θ [rad])`` of the body frame in the world.
        origin : array_like, shape (2,)
            Body-frame origin in the shape's frame [m], e.g. the centroid from
            :meth:`Shape.mass_properties` (the model puts it at the centre of mass).

        Returns
        -------
        Boundary
            New boundary with ``frame="world"``; curvature, rho and kind unchanged.
        """
        q = np.asarray(pose, dtype=float).reshape(-1)
        o = np.asarray(origin, dtype=float).reshape(-1)
        if q.shape != (3,) or not np.all(np.isfinite(q)):
            raise ModelError(f"Boundary.in_world: pose must be 3 finite numbers, got {pose!r}")
        if o.shape != (2,) or not np.all(np.isfinite(o)):
            raise ModelError(f"Boundary.in_world: origin must be 2 finite numbers, got {origin!r}")
        rot = rotation(q[2])
        return Boundary(
            self.s,
            (self.points - o) @ rot.T + q[:2],
            self.normals @ rot.T,
            self.curvature,
            self.rho,
            (self.centres - o) @ rot.T + q[:2],
            self.kind,
            self.shape_name,
            "world",
        )


def transform(boundary: Boundary, pose, origin=(0.0, 0.0)) -> Boundary:
    """Boundary mapped to the world with pose ``(dx, dy, θ)``; see :meth:`Boundary.in_world`."""
    return boundary.in_world(pose, origin)


@dataclass(frozen=True, eq=False)
class MassProperties:
    """Mass properties of a uniform planar body (a prism of the shape).

    Parameters
    ----------
    mass : float
        Mass [kg].
    centroid : ndarray, shape (2,)
        Centre of mass in the shape's frame [m].
    inertia : float
        Moment of inertia about the centre of mass, normal to the plane [kg·m²].
    """

    mass: float
    centroid: np.ndarray
    inertia: float

    def __post_init__(self):
        owner = "MassProperties"
        object.__setattr__(self, "mass", positive(owner, "mass", self.mass, "kg"))
        object.__setattr__(self, "inertia", positive(owner, "inertia", self.inertia, "kg m^2"))
        object.__setattr__(self, "centroid", _shaped(self.centroid, (2,), owner, "centroid"))

    @property
    def mass_matrix(self) -> np.ndarray:
        """``D0 = diag(m, m, I_B)`` of docs/theory/model.rst [kg, kg, kg·m²]."""
        return np.diag([self.mass, self.mass, self.inertia])
