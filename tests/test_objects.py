"""Tests of codesign.objects: every number against an independent reference.

References used: closed forms worked out here (circle, ellipse radii of curvature,
areas and moments, rounded rectangle by decomposition, superellipse areas and
second moments by Dirichlet's integral, the astroid), scipy's complete and
incomplete elliptic integrals and Ramanujan's perimeter formula, central finite
differences of ``point_at`` (speed, tangent, curvature), point-in-polygon tests on
outlines built in the tests, and the implicit equations of the curves.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from matplotlib.path import Path as MplPath
from scipy.interpolate import CubicSpline
from scipy.special import ellipe, ellipeinc

from codesign.errors import ModelError
from codesign.objects import (
    KINDS,
    Boundary,
    Circle,
    Ellipse,
    ExcludedSamplesWarning,
    Polygon,
    SplineShape,
    SuperEllipse,
    transform,
)

A, B = 0.12, 0.08  # the whole-arm example's ellipse [m]


def quiet_sample(shape, n):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExcludedSamplesWarning)
        return shape.sample(n)


def cross2(u, v):
    """z-component of the cross product of 2-D vectors (broadcast)."""
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def peanut_xy(theta, radius=0.05, eps=0.3):
    """Polar peanut r(θ) = R (1 + ε cos 2θ): concave at its waist."""
    r = radius * (1.0 + eps * np.cos(2.0 * theta))
    return np.stack([r * np.cos(theta), r * np.sin(theta)], axis=1)


def peanut_curvature(theta, radius=0.05, eps=0.3):
    """Signed curvature of the polar peanut, (r² + 2r'² − r r'')/(r² + r'²)^(3/2)."""
    r = radius * (1.0 + eps * np.cos(2.0 * theta))
    dr = -2.0 * radius * eps * np.sin(2.0 * theta)
    ddr = -4.0 * radius * eps * np.cos(2.0 * theta)
    return (r * r + 2.0 * dr * dr - r * ddr) / (r * r + dr * dr) ** 1.5


def peanut_spline():
    th = np.linspace(0.0, 2.0 * np.pi, 120, endpoint=False)
    return SplineShape.from_points(peanut_xy(th))


def finite_differences(shape, s, h):
    """First and second central differences of point_at positions in s."""
    p0 = shape.point_at(s).points
    pp, pm = shape.point_at(s + h).points, shape.point_at(s - h).points
    return (pp - pm) / (2.0 * h), (pp - 2.0 * p0 + pm) / h**2


# Smooth shapes and fractions s away from their singular points (axis points, knots
# are fine, polygon junctions excluded).
SMOOTH = {
    "ellipse": (Ellipse(A, B), np.linspace(0.0, 1.0, 37)[:-1]),
    "ellipse_tall": (Ellipse(0.02, 0.15), np.linspace(0.0, 1.0, 37)[:-1]),
    "superellipse_p4": (SuperEllipse(A, B, 4.0), np.linspace(0.02, 0.23, 9)),
    "superellipse_p1.5": (SuperEllipse(A, B, 1.5), np.linspace(0.52, 0.73, 9)),
    "superellipse_p0.5": (SuperEllipse(A, B, 0.5), np.linspace(0.27, 0.48, 9)),
    # mid-way between knots: a cubic spline's third derivative jumps at its knots
    "spline_peanut": (peanut_spline(), np.linspace(0.0, 1.0, 29)[:-1] + 0.5 / 120),
}


# ---------------------------------------------------------------------------
# circle and ellipse: closed forms
# ---------------------------------------------------------------------------


def test_circle_rho_is_r_and_normals_are_points_over_r():
    r = 0.037
    circle = Circle(r)
    b = circle.sample(50)
    np.testing.assert_allclose(b.rho, r, rtol=1e-14)
    np.testing.assert_allclose(b.curvature, 1.0 / r, rtol=1e-14)
    np.testing.assert_allclose(b.normals, b.points / r, atol=1e-14)
    np.testing.assert_allclose(b.centres, 0.0, atol=1e-16)
    assert set(b.kind) == {"curved"}
    np.testing.assert_allclose(b.points[0], [r, 0.0], atol=1e-16)  # start on the +x axis
    m = circle.mass_properties(density=950.0, thickness=0.02)
    assert m.mass == pytest.approx(950.0 * 0.02 * math.pi * r**2, rel=1e-14)
    assert m.inertia == pytest.approx(0.5 * m.mass * r**2, rel=1e-14)
    assert circle.perimeter == pytest.approx(2 * math.pi * r, rel=1e-15)


def test_circle_samples_have_equal_chords_and_run_counter_clockwise():
    b = Circle(0.05).sample(37)
    chords = np.linalg.norm(np.roll(b.points, -1, axis=0) - b.points, axis=1)
    np.testing.assert_allclose(chords, 2 * 0.05 * math.sin(math.pi / 37), rtol=1e-13)
    angles = np.unwrap(np.arctan2(b.points[:, 1], b.points[:, 0]))
    assert np.all(np.diff(angles) > 0)


def test_point_at_wraps_fractions_modulo_one():
    r = 0.05
    s = np.array([1.25, -0.25, 3.0, -1e-30])
    got = Circle(r).point_at(s).points
    ref = r * np.stack([np.cos(2 * np.pi * s), np.sin(2 * np.pi * s)], axis=1)
    np.testing.assert_allclose(got, ref, atol=1e-15)


@pytest.mark.parametrize(("a", "b"), [(A, B), (0.05, 0.2), (0.3, 0.03)])
def test_ellipse_radius_of_curvature_at_axis_points_is_b2_over_a_and_a2_over_b(a, b):
    bd = Ellipse(a, b).sample(8)  # s = 0, 1/4, 1/2, 3/4 are the axis points
    np.testing.assert_allclose(
        bd.points[::2], [[a, 0], [0, b], [-a, 0], [0, -b]], atol=1e-15 * max(a, b)
    )
    np.testing.assert_allclose(bd.rho[::2], [b * b / a, a * a / b] * 2, rtol=1e-13)
    np.testing.assert_allclose(bd.normals[::2], [[1, 0], [0, 1], [-1, 0], [0, -1]], atol=1e-15)
    np.testing.assert_allclose(bd.centres[0], [a - b * b / a, 0.0], atol=1e-15)


def test_ellipse_area_mass_and_inertia_match_closed_forms():
    e = Ellipse(A, B)
    density, thickness = 1050.0, 0.03
    m = e.mass_properties(density, thickness)
    assert e.area == pytest.approx(math.pi * A * B, rel=1e-13)
    assert m.mass == pytest.approx(density * thickness * math.pi * A * B, rel=1e-13)
    assert m.inertia == pytest.approx(m.mass * (A * A + B * B) / 4.0, rel=1e-13)
    np.testing.assert_allclose(m.centroid, 0.0, atol=1e-18)
    np.testing.assert_allclose(m.mass_matrix, np.diag([m.mass, m.mass, m.inertia]))


@pytest.mark.parametrize(("a", "b"), [(A, B), (1.0, 0.1), (0.01, 0.2), (2.0, 2.0)])
def test_ellipse_perimeter_matches_complete_elliptic_integral(a, b):
    big, small = max(a, b), min(a, b)
    exact = 4.0 * big * ellipe(1.0 - (small / big) ** 2)
    assert Ellipse(a, b).perimeter == pytest.approx(exact, rel=1e-13)


def test_ellipse_perimeter_matches_ramanujan_for_moderate_eccentricity():
    h = ((A - B) / (A + B)) ** 2
    ramanujan = math.pi * (A + B) * (1.0 + 3.0 * h / (10.0 + math.sqrt(4.0 - 3.0 * h)))
    assert Ellipse(A, B).perimeter == pytest.approx(ramanujan, rel=1e-9)


@settings(max_examples=25, deadline=None)
@given(a=st.floats(0.01, 1.0), ratio=st.floats(0.2, 1.0), n=st.integers(3, 60))
def test_ellipse_cumulative_arc_length_matches_s(a, ratio, n):
    b = a * ratio  # a >= b
    e = Ellipse(a, b)
    bd = e.sample(n)
    # arc length from (a, 0) to parametric angle t is a [E(e²) − E(π/2 − t | e²)]
    t = np.unwrap(np.arctan2(bd.points[:, 1] / b, bd.points[:, 0] / a))
    m = 1.0 - ratio**2
    arc = a * (ellipe(m) - ellipeinc(np.pi / 2 - t, m))
    perimeter = 4.0 * a * ellipe(m)
    np.testing.assert_allclose(arc, bd.s * perimeter, atol=1e-12 * perimeter)


# ---------------------------------------------------------------------------
# differential geometry against finite differences and point-in-polygon tests
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(SMOOTH))
def test_arc_length_speed_equals_perimeter(name):
    shape, s = SMOOTH[name]
    d1, _ = finite_differences(shape, s, 1e-6)
    np.testing.assert_allclose(np.linalg.norm(d1, axis=1), shape.perimeter, rtol=1e-8)


@pytest.mark.parametrize("name", [*sorted(SMOOTH), "rounded_rectangle"])
def test_normals_are_unit_and_orthogonal_to_finite_difference_tangent(name):
    if name == "rounded_rectangle":
        shape, s = Polygon.rectangle(0.1, 0.06, 0.012), np.linspace(0.0, 1.0, 41)[:-1] + 0.003
    else:
        shape, s = SMOOTH[name]
    b = shape.point_at(s)
    d1, _ = finite_differences(shape, s, 1e-6)
    tangent = d1 / np.linalg.norm(d1, axis=1)[:, None]
    np.testing.assert_allclose(np.linalg.norm(b.normals, axis=1), 1.0, rtol=1e-14)
    np.testing.assert_allclose(np.sum(b.normals * tangent, axis=1), 0.0, atol=1e-7)
    np.testing.assert_allclose(b.tangents, tangent, atol=1e-7)  # counter-clockwise


@pytest.mark.parametrize("name", sorted(SMOOTH))
def test_curvature_matches_finite_difference_curvature(name):
    shape, s = SMOOTH[name]
    got = shape.point_at(s).curvature
    h = 1e-3 / (shape.perimeter * np.abs(got).max())  # step ~ 1e-3 of the smallest radius
    d1, d2 = finite_differences(shape, s, h)
    kappa = (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.linalg.norm(d1, axis=1) ** 3
    np.testing.assert_allclose(got, kappa, rtol=2e-5, atol=1e-6 * np.abs(kappa).max())


@pytest.mark.parametrize("p", [0.5, 1.0, 1.5, 2.0, 4.0, 9.0])
def test_superellipse_normals_point_outward_by_its_implicit_equation(p):
    shape = SuperEllipse(A, B, p)
    b = quiet_sample(shape, 101)
    eps = 1e-4 * B

    def level(xy):
        return np.abs(xy[:, 0] / A) ** p + np.abs(xy[:, 1] / B) ** p

    np.testing.assert_allclose(level(b.points), 1.0, rtol=1e-12)
    smooth = b.kind != "corner"
    assert np.all(level(b.points[smooth] + eps * b.normals[smooth]) > 1.0)
    assert np.all(level(b.points[smooth] - eps * b.normals[smooth]) < 1.0)


def test_spline_normals_point_outward_of_the_dense_analytic_outline():
    b = quiet_sample(peanut_spline(), 97)
    outline = MplPath(peanut_xy(np.linspace(0.0, 2 * np.pi, 20000, endpoint=False)))
    eps = 1e-3 * 0.05
    assert not outline.contains_points(b.points + eps * b.normals).any()
    assert outline.contains_points(b.points - eps * b.normals).all()


def test_star_polygon_normals_point_outward_of_its_vertex_outline():
    star = star_polygon()
    b = quiet_sample(star, 203)
    outline = MplPath(star.vertices)
    eps = 1e-5
    assert not outline.contains_points(b.points + eps * b.normals).any()
    # stepping inward from right beside a 36° tip would leave through the other edge
    clear = np.min(np.linalg.norm(b.points[:, None] - star.vertices, axis=2), axis=1) > 10 * eps
    assert outline.contains_points(b.points[clear] - eps * b.normals[clear]).all()


# ---------------------------------------------------------------------------
# polygons
# ---------------------------------------------------------------------------


def star_polygon(tips=5, r_out=0.05, r_in=0.02):
    ang = np.pi / 2 + np.arange(2 * tips) * np.pi / tips
    rad = np.where(np.arange(2 * tips) % 2 == 0, r_out, r_in)
    return Polygon(np.stack([rad * np.cos(ang), rad * np.sin(ang)], axis=1))


def test_polygon_edges_are_flat_with_constant_normals_perpendicular_to_edges():
    verts = np.array([[0.0, 0.0], [0.07, -0.01], [0.09, 0.04], [0.03, 0.08], [-0.02, 0.05]])
    b = Polygon(verts).sample(157)
    flat = b.kind == "flat"
    assert flat.sum() >= 150  # only samples on a vertex can be anything else
    np.testing.assert_array_equal(b.rho[flat], np.inf)
    np.testing.assert_array_equal(b.curvature[flat], 0.0)
    assert np.isnan(b.centres[flat]).all()
    centre = verts.mean(axis=0)
    for i in range(len(verts)):
        p, q = verts[i], verts[(i + 1) % len(verts)]
        u = (q - p) / np.linalg.norm(q - p)
        t = (b.points - p) @ u
        on_edge = flat & (np.abs(cross2(u, b.points - p)) < 1e-14) & (t > 0)
        on_edge &= t < np.linalg.norm(q - p)
        assert on_edge.sum() > 10
        nrm = b.normals[on_edge]
        np.testing.assert_allclose(nrm @ u, 0.0, atol=1e-15)
        np.testing.assert_allclose(nrm, np.broadcast_to(nrm[0], nrm.shape), atol=1e-15)
        assert nrm[0] @ (0.5 * (p + q) - centre) > 0  # outward of this convex polygon


def test_rectangle_area_centroid_and_inertia_match_closed_forms():
    a, b, x0, y0 = 0.09, 0.05, 0.3, -0.2
    cw = np.array([[x0, y0], [x0, y0 + b], [x0 + a, y0 + b], [x0 + a, y0]])  # clockwise
    rect = Polygon(cw)
    m = rect.mass_properties(density=2700.0, thickness=0.004)
    assert rect.area == pytest.approx(a * b, rel=1e-13)
    assert rect.perimeter == pytest.approx(2 * (a + b), rel=1e-14)
    assert m.mass == pytest.approx(2700.0 * 0.004 * a * b, rel=1e-13)
    np.testing.assert_allclose(m.centroid, [x0 + a / 2, y0 + b / 2], rtol=1e-13)
    assert m.inertia == pytest.approx(m.mass * (a * a + b * b) / 12.0, rel=1e-9)
    # normalised to counter-clockwise, first vertex kept
    np.testing.assert_array_equal(rect.vertices[0], cw[0])
    np.testing.assert_array_equal(rect.vertices[1], cw[3])


def rounded_rectangle_polar_moment(a, b, r):
    """∫∫(x² + y²) dA of a centred rounded rectangle, by decomposition into 3 + 4 parts."""

    def rect(w, h, cx, cy):
        return w * h * (w * w + h * h) / 12.0 + w * h * (cx * cx + cy * cy)

    total = rect(a, b - 2 * r, 0, 0) + 2 * rect(a - 2 * r, r, 0, (b - r) / 2)
    area_q, offset = math.pi * r * r / 4, 4 * r / (3 * math.pi)
    cx, cy = a / 2 - r, b / 2 - r  # quarter-disc centre (first quadrant; the others mirror)
    about_centre = math.pi * r**4 / 8
    total += 4 * (about_centre + 2 * area_q * offset * (cx + cy) + area_q * (cx * cx + cy * cy))
    return total


def test_rounded_rectangle_corner_samples_have_rho_r_and_area_closed_form():
    a, b, r = 0.10, 0.06, 0.015
    rr = Polygon.rectangle(a, b, corner_radius=r)
    bd = rr.sample(400)
    assert rr.area == pytest.approx(a * b - (4 - math.pi) * r * r, rel=1e-13)
    assert rr.perimeter == pytest.approx(2 * (a + b) - 8 * r + 2 * math.pi * r, rel=1e-14)
    m = rr.mass_properties(1000.0, 0.01)
    assert m.inertia == pytest.approx(1000.0 * 0.01 * rounded_rectangle_polar_moment(a, b, r))
    centres = np.array([[sx * (a / 2 - r), sy * (b / 2 - r)] for sx in (1, -1) for sy in (1, -1)])
    in_corner = (np.abs(bd.points[:, 0]) > a / 2 - r) & (np.abs(bd.points[:, 1]) > b / 2 - r)
    assert in_corner.sum() >= 40
    np.testing.assert_array_equal(bd.kind[in_corner], "curved")
    np.testing.assert_allclose(bd.rho[in_corner], r, rtol=1e-13)
    nearest = centres[np.argmin(np.linalg.norm(bd.points[:, None] - centres, axis=2), axis=1)]
    np.testing.assert_allclose(bd.centres[in_corner], nearest[in_corner], atol=1e-15)
    np.testing.assert_array_equal(bd.kind[~in_corner], "flat")
    assert len(bd.excluded) == 0 and len(bd.candidates) == 400


@settings(max_examples=30, deadline=None)
@given(
    gaps=st.lists(st.floats(0.3, 1.5), min_size=3, max_size=9),
    aspect=st.floats(0.4, 1.0),
    frac=st.floats(0.0, 1.0),
)
def test_rounded_convex_polygon_area_and_perimeter_match_closed_forms(gaps, aspect, frac):
    ang = np.cumsum(gaps) * 2 * np.pi / np.sum(gaps)
    verts = np.stack([0.05 * np.cos(ang), 0.05 * aspect * np.sin(ang)], axis=1)
    edges = np.roll(verts, -1, axis=0) - verts
    length = np.linalg.norm(edges, axis=1)
    e_in = np.roll(edges, 1, axis=0)
    turn = np.arctan2(cross2(e_in, edges), np.sum(e_in * edges, axis=1))
    tan_half = np.tan(turn / 2)
    r = frac * np.min(length / (tan_half + np.roll(tan_half, -1)))
    shoelace = 0.5 * np.sum(cross2(verts, np.roll(verts, -1, axis=0)))
    poly = Polygon(verts, corner_radius=r)
    assert poly.area == pytest.approx(shoelace - r * r * np.sum(tan_half - turn / 2), rel=1e-12)
    perimeter = np.sum(length) - 2 * r * np.sum(tan_half) + 2 * np.pi * r
    assert poly.perimeter == pytest.approx(perimeter, rel=1e-12)
    b = quiet_sample(poly, 64)
    np.testing.assert_allclose(b.rho[b.kind == "curved"], r, rtol=1e-12)


def test_rounded_l_shape_keeps_its_reflex_corner_sharp_and_concave():
    r = 0.2
    ell = Polygon([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]], corner_radius=r)
    assert ell.area == pytest.approx(3 - 5 * (1 - math.pi / 4) * r * r, rel=1e-13)
    assert ell.perimeter == pytest.approx(8 - 10 * r + 2.5 * math.pi * r, rel=1e-14)
    # from the start (1, 0): half edge, arc, edge, arc, edge up to the reflex vertex (1, 1)
    arc = (1 - r) + math.pi * r / 2 + (1 - 2 * r) + math.pi * r / 2 + (1 - r)
    b = ell.point_at(arc / ell.perimeter)
    assert b.kind[0] == "concave" and b.rho[0] == 0 and b.curvature[0] == -np.inf
    np.testing.assert_allclose(b.points[0], [1, 1], atol=1e-15)
    np.testing.assert_allclose(b.normals[0], [math.sqrt(0.5)] * 2, atol=1e-15)
    assert "concave corner" in b.excluded[0][1]
    assert set(quiet_sample(ell, 101).kind) == {"flat", "curved"}  # 101 misses the vertex


def test_rounding_that_cuts_into_a_notch_is_rejected():
    # a notch reaches to (0.05, 0.05) near the corner (0, 0); the fillet of radius r
    # centred at (r, r) cuts it off once |(0.05, 0.05) − (r, r)| > r, i.e. r > 0.17
    notch = [(0, 0), (10, 0), (10, 0.5), (0.05, 0.05), (10, 1.5), (10, 10), (0, 10)]
    assert Polygon(notch, corner_radius=0.1).area < 95.025
    with pytest.raises(ValueError, match="rounded boundary self-intersect"):
        Polygon(notch, corner_radius=0.2)


def test_square_samples_on_vertices_are_corners_with_bisector_normals():
    with pytest.warns(ExcludedSamplesWarning, match="4 are sharp corners"):
        b = Polygon.rectangle(0.04, 0.04).sample(8)  # starts mid-edge: odd samples on vertices
    corner = np.arange(1, 8, 2)
    np.testing.assert_array_equal(b.kind[corner], "corner")
    np.testing.assert_array_equal(b.rho[corner], 0.0)
    np.testing.assert_allclose(np.abs(b.points[corner]), 0.02, rtol=1e-15)
    np.testing.assert_allclose(b.normals[corner], b.points[corner] / (0.02 * math.sqrt(2)))
    np.testing.assert_array_equal(b.candidates, [0, 2, 4, 6])
    assert [i for i, _ in b.excluded] == corner.tolist()


def test_star_polygon_reflex_vertices_are_concave_and_excluded():
    with pytest.warns(ExcludedSamplesWarning, match="5 of 20 samples are concave"):
        b = star_polygon().sample(20)  # equal edges: odd samples land on the vertices
    inner = np.hypot(*b.points.T) < 0.03
    np.testing.assert_array_equal(np.flatnonzero(inner), [1, 5, 9, 13, 17])
    np.testing.assert_array_equal(b.kind[inner], "concave")
    np.testing.assert_array_equal(b.kind[[3, 7, 11, 15, 19]], "corner")
    np.testing.assert_array_equal(b.candidates, np.arange(0, 20, 2))
    reasons = dict(b.excluded)
    assert set(reasons) == set(range(1, 20, 2))
    assert all("concave" in reasons[i] for i in (1, 5, 9, 13, 17))
    np.testing.assert_allclose(np.hypot(*b.points[inner].T), 0.02, rtol=1e-14)


# ---------------------------------------------------------------------------
# splines
# ---------------------------------------------------------------------------


def test_spline_through_circle_points_recovers_radius_area_and_perimeter():
    r = 0.05
    th = np.linspace(0.0, 2 * np.pi, 200, endpoint=False)
    spline = SplineShape.from_points(r * np.stack([np.cos(th), np.sin(th)], axis=1))
    b = spline.sample(333)
    np.testing.assert_allclose(b.rho, r, rtol=1e-3)
    np.testing.assert_allclose(np.linalg.norm(b.points, axis=1), r, rtol=1e-6)
    assert spline.area == pytest.approx(math.pi * r * r, rel=1e-4)
    assert spline.perimeter == pytest.approx(2 * math.pi * r, rel=1e-4)
    np.testing.assert_allclose(spline.mass_properties(1.0, 1.0).centroid, 0.0, atol=1e-9)
    assert spline.mass_properties(1.0, 1.0).inertia == pytest.approx(0.5 * math.pi * r**4, 1e-4)


def test_spline_area_matches_a_dense_independent_scipy_outline():
    th = np.linspace(0.0, 2 * np.pi, 40, endpoint=False)
    pts = peanut_xy(th)
    closed = np.concatenate([pts, pts[:1]])
    tau = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(closed, axis=0), axis=1))])
    dense = CubicSpline(tau, closed, bc_type="periodic")(np.linspace(0, tau[-1], 200001))
    shoelace = 0.5 * np.sum(dense[:-1, 0] * dense[1:, 1] - dense[1:, 0] * dense[:-1, 1])
    length = np.sum(np.linalg.norm(np.diff(dense, axis=0), axis=1))
    shape = SplineShape.from_points(pts)
    assert shape.area == pytest.approx(shoelace, rel=1e-9)
    assert shape.perimeter == pytest.approx(length, rel=1e-9)
    np.testing.assert_allclose(shape.sample(3).points[0], pts[0], atol=1e-16)  # start point


def test_spline_drops_closing_point_and_normalises_clockwise_input():
    th = np.linspace(0.0, 2 * np.pi, 30, endpoint=False)
    pts = peanut_xy(th)
    clockwise = np.concatenate([pts[::-1], pts[-1:]])  # reversed and closed
    shape = SplineShape.from_points(clockwise)
    assert len(shape.points) == 30
    assert shape.area > 0
    b = quiet_sample(shape, 50)
    outline = MplPath(peanut_xy(np.linspace(0.0, 2 * np.pi, 5000, endpoint=False)))
    assert not outline.contains_points(b.points + 1e-4 * b.normals).any()


def test_peanut_spline_concave_samples_match_analytic_curvature_and_are_excluded():
    shape = peanut_spline()
    with pytest.warns(ExcludedSamplesWarning, match="samples are concave") as rec:
        b = shape.sample(120)
    kappa = peanut_curvature(np.arctan2(b.points[:, 1], b.points[:, 0]))
    clear = np.abs(kappa) * 0.05 > 0.1  # away from the inflection points
    np.testing.assert_array_equal(b.kind[clear] == "concave", kappa[clear] < 0)
    concave = np.flatnonzero(b.kind == "concave")
    assert len(concave) > 10
    assert f"{len(concave)} of 120" in str(rec[0].message)
    assert not set(concave) & set(b.candidates)
    assert {i for i, _ in b.excluded} == set(concave)
    np.testing.assert_allclose(b.curvature[clear], kappa[clear], rtol=2e-2)  # spline error


def brute_force_crossings(poly):
    """Proper crossings of non-adjacent segments of a closed polyline, all pairs."""
    p, q = poly, np.roll(poly, -1, axis=0)
    found = []
    for i in range(len(p)):
        for j in range(i + 2, len(p) - (i == 0)):
            d1, d2 = cross2(q[j] - p[j], p[i] - p[j]), cross2(q[j] - p[j], q[i] - p[j])
            d3, d4 = cross2(q[i] - p[i], p[j] - p[i]), cross2(q[i] - p[i], q[j] - p[i])
            if d1 * d2 < 0 and d3 * d4 < 0:
                found.append((i, j))
    return found


def test_spline_whose_overshoot_loops_is_rejected_naming_the_intervals():
    pts = np.array(
        [[0.72, 0.48], [1.0, 0.78], [0.83, 0.26], [0.15, 0.2], [0.43, 0.51], [0.19, 0.78]]
    )
    assert not brute_force_crossings(pts)  # the control polygon is simple
    closed = np.concatenate([pts, pts[:1]])
    tau = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(closed, axis=0), axis=1))])
    dense = CubicSpline(tau, closed, bc_type="periodic")(np.linspace(0, tau[-1], 300)[:-1])
    assert brute_force_crossings(dense)  # ... but the spline through it is not
    with pytest.raises(ValueError, match=r"points\[4\]-points\[5\]|points\[5\]-points\[4\]"):
        SplineShape.from_points(pts)


def test_spline_from_csv_reads_header_and_comments(tmp_path):
    pts = peanut_xy(np.linspace(0.0, 2 * np.pi, 25, endpoint=False))
    lines = ["# fruit contour [m]", "x,y", *(f"{x:.17g}, {y:.17g}" for x, y in pts), ""]
    path = tmp_path / "fruit.csv"
    path.write_text("\n".join(lines))
    shape = SplineShape.from_csv(path)
    np.testing.assert_array_equal(shape.points, pts)


def test_spline_from_csv_bad_row_names_file_and_line(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text("x,y\n0.1,0\n0,0.1\n-0.1,zero\n0,-0.1\n")
    with pytest.raises(ValueError, match=r"bad\.csv:4: expected two numbers"):
        SplineShape.from_csv(path)
    path.write_text("0.1,0\n0,0.1,7\n")
    with pytest.raises(ValueError, match=r"bad\.csv:2"):
        SplineShape.from_csv(path)
    with pytest.raises(ValueError, match="cannot read"):
        SplineShape.from_csv(tmp_path / "missing.csv")


# ---------------------------------------------------------------------------
# superellipses
# ---------------------------------------------------------------------------


def test_superellipse_p2_equals_the_ellipse():
    sup, ell = SuperEllipse(A, B, 2.0), Ellipse(A, B)
    s = np.linspace(0.0, 1.0, 77, endpoint=False)
    bs, be = sup.point_at(s), ell.point_at(s)
    np.testing.assert_allclose(bs.points, be.points, atol=1e-13)
    np.testing.assert_allclose(bs.normals, be.normals, atol=1e-12)
    np.testing.assert_allclose(bs.curvature, be.curvature, rtol=1e-11)
    assert sup.perimeter == pytest.approx(ell.perimeter, rel=1e-14)
    assert sup.area == pytest.approx(ell.area, rel=1e-14)
    assert sup.mass_properties(1.0, 1.0).inertia == pytest.approx(
        ell.mass_properties(1.0, 1.0).inertia, rel=1e-13
    )


@pytest.mark.parametrize("p", [0.5, 2 / 3, 1.0, 1.5, 3.0, 4.0, 8.0])
def test_superellipse_area_and_second_moments_match_dirichlet_integrals(p):
    shape = SuperEllipse(A, B, p)
    g = math.gamma
    # ∫∫_{u,v>=0, u^p+v^p<=1} u^(α-1) v^(β-1) = Γ(α/p) Γ(β/p) / (p² Γ((α+β)/p + 1))
    area = 4 * A * B * g(1 / p) ** 2 / (p * p * g(2 / p + 1))
    second = g(3 / p) * g(1 / p) / (p * p * g(4 / p + 1))
    polar = 4 * A * B * (A * A + B * B) * second
    assert shape.area == pytest.approx(area, rel=1e-12)
    assert shape.mass_properties(1.0, 1.0).inertia == pytest.approx(polar, rel=1e-12)


def test_superellipse_perimeters_match_rhombus_and_astroid_closed_forms():
    assert SuperEllipse(A, B, 1.0).perimeter == pytest.approx(4 * math.hypot(A, B), rel=1e-13)
    assert SuperEllipse(A, A, 2 / 3).perimeter == pytest.approx(6 * A, rel=1e-12)


def test_superellipse_p4_perimeter_matches_a_dense_polyline():
    t = np.linspace(0.0, 2 * np.pi, 2**20, endpoint=False)
    c, s = np.cos(t), np.sin(t)
    xy = np.stack([A * np.sign(c) * np.abs(c) ** 0.5, B * np.sign(s) * np.abs(s) ** 0.5], 1)
    length = np.sum(np.linalg.norm(np.roll(xy, -1, axis=0) - xy, axis=1))
    assert SuperEllipse(A, B, 4.0).perimeter == pytest.approx(length, rel=1e-9)


def test_astroid_radius_of_curvature_is_three_a_sin_t_cos_t_and_concave():
    a = 0.05
    shape = SuperEllipse(a, a, 2 / 3)
    b = shape.point_at(np.linspace(0.01, 0.24, 13))  # first quadrant, off the cusps
    cos_t, sin_t = np.cbrt(b.points[:, 0] / a), np.cbrt(b.points[:, 1] / a)
    np.testing.assert_allclose(b.rho, 3 * a * sin_t * cos_t, rtol=1e-10)
    np.testing.assert_array_equal(b.kind, "concave")


def test_superellipse_p4_is_flat_at_axis_points_and_convex_elsewhere():
    shape = SuperEllipse(A, B, 4.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error", ExcludedSamplesWarning)  # nothing is excluded
        b = shape.sample(64)
    axis = np.arange(0, 64, 16)
    np.testing.assert_array_equal(b.kind[axis], "flat")
    np.testing.assert_array_equal(b.rho[axis], np.inf)
    np.testing.assert_array_equal(b.curvature[axis], 0.0)
    assert np.all(b.curvature > 0) or np.all(b.curvature[np.setdiff1d(np.arange(64), axis)] > 0)
    # near (a, 0): x = a (1 − (y/b)^4)^(1/4) ≈ a − a y⁴/(4 b⁴), so κ ≈ |x''| = 3 a y²/b⁴
    near = shape.point_at(np.array([0.002, 0.004]))
    y = near.points[:, 1]
    np.testing.assert_allclose(near.curvature, 3 * A * y**2 / B**4, rtol=2e-3)


def test_superellipse_below_one_is_concave_everywhere_with_cusp_corners():
    shape = SuperEllipse(A, B, 0.5)
    with pytest.warns(ExcludedSamplesWarning, match="60 of 64 samples are concave and 4"):
        b = shape.sample(64)
    assert len(b.candidates) == 0
    assert len(b.excluded) == 64
    np.testing.assert_array_equal(b.kind[::16], "corner")
    # concavity, independently: chord midpoints of neighbouring samples lie outside
    mid = 0.5 * (b.points + np.roll(b.points, -1, axis=0))
    assert np.all(np.abs(mid[:, 0] / A) ** 0.5 + np.abs(mid[:, 1] / B) ** 0.5 > 1.0)


def test_superellipse_between_one_and_two_has_curvature_singular_axis_points():
    b = quiet_sample(SuperEllipse(A, B, 1.5), 12)
    np.testing.assert_array_equal(b.kind[::3], "corner")
    np.testing.assert_array_equal(b.rho[::3], 0.0)
    np.testing.assert_allclose(b.normals[::3], [[1, 0], [0, 1], [-1, 0], [0, -1]], atol=1e-15)
    assert set(b.kind[np.setdiff1d(np.arange(12), [0, 3, 6, 9])]) == {"curved"}


# ---------------------------------------------------------------------------
# Boundary: read-only, subsets, world frame
# ---------------------------------------------------------------------------


def test_boundary_arrays_are_read_only_and_kinds_valid():
    b = Ellipse(A, B).sample(10)
    for name in ("s", "points", "normals", "curvature", "rho", "centres", "kind"):
        with pytest.raises(ValueError, match="read-only"):
            getattr(b, name)[0] = 0
    assert set(b.kind) <= set(KINDS)
    assert b.n == 10 and b.shape_name.startswith("ellipse")
    sub = b.take([2, 5])
    np.testing.assert_array_equal(sub.points, b.points[[2, 5]])


def test_in_world_rotates_and_translates_points_normals_and_centres():
    pose = (0.02, 0.17, 0.7)
    body = Ellipse(A, B).sample(24)
    world = body.in_world(pose)
    c, s = math.cos(0.7), math.sin(0.7)
    # back to the body frame by the inverse rotation, then the implicit equation
    rel = world.points - [0.02, 0.17]
    xb, yb = c * rel[:, 0] + s * rel[:, 1], -s * rel[:, 0] + c * rel[:, 1]
    np.testing.assert_allclose((xb / A) ** 2 + (yb / B) ** 2, 1.0, rtol=1e-13)
    grad = np.stack([xb / A**2, yb / B**2], 1)
    grad_world = np.stack([c * grad[:, 0] - s * grad[:, 1], s * grad[:, 0] + c * grad[:, 1]], 1)
    np.testing.assert_allclose(
        world.normals, grad_world / np.linalg.norm(grad_world, axis=1)[:, None], atol=1e-14
    )
    np.testing.assert_allclose(
        np.linalg.norm(world.centres - world.points, axis=1), world.rho, rtol=1e-13
    )
    assert world.frame == "world"
    np.testing.assert_array_equal(world.rho, body.rho)
    np.testing.assert_allclose(transform(body, pose).points, world.points)


def test_in_world_with_origin_at_centroid_puts_a_circle_around_the_pose():
    r, offset = 0.03, np.array([0.4, -0.1])
    th = np.linspace(0, 2 * np.pi, 300, endpoint=False)
    shape = SplineShape.from_points(offset + r * np.stack([np.cos(th), np.sin(th)], 1))
    centroid = shape.mass_properties(1.0, 1.0).centroid
    world = shape.sample(40).in_world((1.0, 2.0, -2.0), origin=centroid)
    np.testing.assert_allclose(np.linalg.norm(world.points - [1.0, 2.0], axis=1), r, rtol=1e-7)
    flat = quiet_sample(Polygon.rectangle(0.02, 0.01), 12).in_world((0.0, 0.0, 1.0))
    assert np.isnan(flat.centres[flat.kind == "flat"]).all()


# ---------------------------------------------------------------------------
# bad input
# ---------------------------------------------------------------------------

BOWTIE = [[0, 0], [1, 1], [1, 0], [0, 1]]  # zero signed area, but the edges cross
CROSSED = [[0, 0], [2, 0], [2, 2], [0, 2], [1, -1]]  # edge 3 crosses edge 0 at (2/3, 0)
SQUARE = [[0, 0], [1, 0], [1, 1], [0, 1]]
BAD = {
    "circle_negative": (lambda: Circle(-1.0), "r must be finite and > 0"),
    "circle_nan": (lambda: Circle(float("nan")), "r must be finite"),
    "circle_text": (lambda: Circle("big"), "r must be a number"),
    "ellipse_zero": (lambda: Ellipse(0.0, 1.0), "a must be finite and > 0"),
    "superellipse_p0": (lambda: SuperEllipse(1, 1, 0), "p must be finite and > 0"),
    "superellipse_pinf": (lambda: SuperEllipse(1, 1, math.inf), "p must be finite"),
    "superellipse_range": (lambda: SuperEllipse(1, 1, 0.01), r"p must be in \[0.05, 500\]"),
    "polygon_two": (lambda: Polygon([[0, 0], [1, 0]]), "at least 3"),
    "polygon_closing_only": (lambda: Polygon([[0, 0], [1, 0], [0, 0]]), "at least 3"),
    "polygon_repeated": (lambda: Polygon([[0, 0], [1, 0], [1, 0], [0, 1]]), "repeated"),
    "polygon_collinear": (lambda: Polygon([[0, 0], [1, 1], [2, 2]]), "zero area"),
    "polygon_vertex_on_edge": (lambda: Polygon([[0, 0], [1, 0], [2, 0], [1, 1]]), "collinear"),
    "polygon_bowtie": (lambda: Polygon(BOWTIE), "self-intersecting"),
    "polygon_self_intersecting": (lambda: Polygon(CROSSED), r"self-intersecting \(edges 0 and 3\)"),
    "polygon_spike": (lambda: Polygon([[0, 0], [2, 0], [1, 0], [1, 1]]), "self-intersecting"),
    "polygon_nan": (lambda: Polygon([[0, 0], [1, np.nan], [0, 1]]), r"vertices\[1\] is not fin"),
    "polygon_shape": (lambda: Polygon(np.zeros((4, 3))), r"shape \(N, 2\)"),
    "polygon_radius_negative": (lambda: Polygon(SQUARE, -0.1), "corner_radius must be"),
    "polygon_radius_large": (lambda: Polygon(SQUARE, 0.6), "too large for edge 0"),
    "spline_two": (lambda: SplineShape.from_points([[0, 0], [1, 0]]), "at least 3"),
    "spline_repeated": (
        lambda: SplineShape.from_points([[0, 0], [1, 0], [1, 0], [0, 1]]),
        "repeated consecutive",
    ),
    "spline_zero_area": (lambda: SplineShape.from_points([[0, 0], [1, 0], [2, 0]]), "zero area"),
    "spline_figure_eight": (lambda: SplineShape.from_points(BOWTIE), "self-intersecting"),
    "spline_crossed": (lambda: SplineShape.from_points(CROSSED), "control polygon is self-int"),
    "spline_inf": (lambda: SplineShape.from_points([[0, 0], [np.inf, 0], [0, 1]]), "not finite"),
    "sample_two": (lambda: Circle(1).sample(2), "integer n >= 3"),
    "sample_float": (lambda: Circle(1).sample(10.0), "integer n >= 3"),
    "point_at_nan": (lambda: Circle(1).point_at([0.1, np.nan]), "finite"),
    "density": (lambda: Circle(1).mass_properties(-1.0, 0.1), "density must be"),
    "thickness": (lambda: Circle(1).mass_properties(1.0, 0.0), "thickness must be"),
    "pose": (lambda: Circle(1).sample(3).in_world((0, 0)), "pose must be 3"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_raises_value_error_naming_the_problem(case):
    make, message = BAD[case]
    with pytest.raises(ValueError, match=message) as info:
        make()
    assert isinstance(info.value, ModelError)


def test_rounded_polygon_reports_the_largest_radius_that_fits():
    with pytest.raises(ValueError, match=r"largest corner_radius that fits is 0\.5 m"):
        Polygon(SQUARE, 0.6)
    assert Polygon(SQUARE, 0.5).area == pytest.approx(math.pi * 0.25, rel=1e-13)  # a disc


def test_boundary_rejects_inconsistent_arrays_and_unknown_kinds():
    ok = dict(
        s=[0.0],
        points=[[1.0, 0.0]],
        normals=[[1.0, 0.0]],
        curvature=[1.0],
        rho=[1.0],
        centres=[[0.0, 0.0]],
        kind=["curved"],
    )
    Boundary(**ok)
    with pytest.raises(ValueError, match="points must have shape"):
        Boundary(**{**ok, "points": [[1.0, 0.0, 0.0]]})
    with pytest.raises(ValueError, match="kind must be one of"):
        Boundary(**{**ok, "kind": ["round"]})


def test_every_shape_pickles_after_its_caches_are_built():
    """Process pools and Dask ship shapes to workers: pickling must survive caches."""
    import pickle

    t = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    shapes = [
        Circle(0.05),
        Ellipse(0.12, 0.08),
        SuperEllipse(0.1, 0.05, 4.0),
        Polygon([[-0.03, -0.02], [0.03, -0.02], [0.02, 0.02], [-0.02, 0.02]], corner_radius=0.002),
        SplineShape.from_points(np.c_[np.cos(t), 0.7 * np.sin(t)] * 0.05),
    ]
    for shape in shapes:
        before = shape.sample(24)
        copy = pickle.loads(pickle.dumps(shape))
        np.testing.assert_allclose(copy.sample(24).points, before.points, rtol=0, atol=1e-15)
        assert copy.area == shape.area
