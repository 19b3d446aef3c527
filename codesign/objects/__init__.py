"""Planar object shapes and their boundaries sampled uniformly in arc length.

docs/theory/model.rst: every candidate contact point ``p`` (body frame) needs the outward
unit normal ``ν``, the radius of curvature ``ρ`` and the centre of curvature
``x_cc = p − ρ ν``. A flat edge has ``ρ = ∞`` and no centre (``NaN``): it is its
own kind, not a big number.

Shapes (frozen dataclasses, given in their own frame, validated on creation):
:class:`Circle`, :class:`Ellipse`, :class:`SuperEllipse`, :class:`Polygon`
(optionally with rounded convex corners) and :class:`SplineShape` (a closed
periodic cubic spline, e.g. a fruit contour read from CSV). All implement
:class:`Shape`: ``perimeter``, ``area``, ``point_at(s)``, ``sample(n)`` and
``mass_properties(density, thickness)``.

Boundary positions are arc-length fractions ``s ∈ [0, 1)`` measured
counter-clockwise from a start point that each shape documents. Each sample has a
``kind``:

- ``"curved"``: convex, ``0 < ρ < ∞`` (a rounded polygon corner is curved);
- ``"flat"``: zero curvature, ``ρ = ∞``, centre ``NaN`` (a polygon edge; also the
  isolated zero-curvature axis points of a superellipse with ``p > 2``);
- ``"concave"``: curvature ``< 0`` (a reflex polygon vertex: ``−∞``, ``ρ = 0``);
- ``"corner"``: a sharp convex corner or a curvature singularity, ``ρ = 0``,
  centre = the point, normal = the bisector of the two one-sided normals.

Only curved and flat samples are contact candidates (:attr:`Boundary.candidates`);
the others are listed with the reason in :attr:`Boundary.excluded`.

Numerics: arc length, its inverse (Newton safeguarded by bisection) and the
area moments (Green's theorem, ``∮ f (x dy − y dx)``) use composite 16-point
Gauss–Legendre quadrature on panels graded towards weak singularities, so they
are accurate to ~1e-13 relative; circles are closed form.

Import convention::

    import codesign as cds
    from codesign.objects import Ellipse

    boundary = Ellipse(a=0.12, b=0.08).sample(64)
    world = boundary.in_world((0.02, 0.17, 0.0))
"""

from __future__ import annotations

from codesign.objects._boundary import Boundary, MassProperties, transform
from codesign.objects._numerics import KINDS, ExcludedSamplesWarning
from codesign.objects._shapes import (
    Circle,
    Ellipse,
    Polygon,
    Shape,
    SplineShape,
    SuperEllipse,
)

__all__ = [
    "KINDS",
    "Boundary",
    "Circle",
    "Ellipse",
    "ExcludedSamplesWarning",
    "MassProperties",
    "Polygon",
    "Shape",
    "SplineShape",
    "SuperEllipse",
    "transform",
]
