"""Tests of codesign.nlp's contact search (Algorithm 6.2's continuous mode).

References: a quintic polynomial (which the quintic Hermite curve must reproduce
exactly), each shape's own exact boundary evaluation (points, normals,
curvature) and central differences of it, the least-norm split of an object's
weight between two contacts (closed form ``|W|²/2``), and the ordinary NLP
solved with the contacts held fixed on a fine grid of positions.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from problems import assert_within_limits, whole_arm_ellipse

from codesign.errors import ModelError
from codesign.nlp import ContactPatch, ContactSearchNLP, NLPOptions, build_nlp, hermite_curve
from codesign.objects import (
    Circle,
    Ellipse,
    ExcludedSamplesWarning,
    Polygon,
    SplineShape,
    SuperEllipse,
)
from codesign.planning import Planner, PlanOptions
from codesign.scenario import ObjectScenario

FREE = ("base_x", "base_y")
POSE = np.array([0.02, 0.17, 0.0])  # the whole-arm paper's object pose [m, m, rad]


@functools.cache
def _curve(knots: int):
    return hermite_curve(knots)  # built once per knot count, evaluated at many t


def _curve_at(patch: ContactPatch, t: float):
    """Point, unit normal and curvature of the patch's curve at t (from the Function)."""
    m = patch.knots
    par = patch.parameters()
    P, D1, D2 = (par[i * 2 * m : (i + 1) * 2 * m].reshape(m, 2).T for i in range(3))
    out = _curve(m)(t=t, points=P, d1=D1, d2=D2)
    p, d1, d2 = (np.array(out[name]).ravel() for name in ("point", "d_point", "dd_point"))
    speed = np.linalg.norm(d1)
    normal = np.array([d1[1], -d1[0]]) / speed
    return p, normal, (d1[0] * d2[1] - d1[1] * d2[0]) / speed**3, d1


def test_hermite_curve_reproduces_a_quintic_polynomial_exactly():
    rng = np.random.default_rng(3)
    coef = rng.normal(size=(2, 6))  # p(t) = Σ c_j t^j, a quintic in each coordinate

    def poly(t, der=0):
        return np.array([np.polyval(np.polyder(c[::-1], der), t) if der else np.polyval(c[::-1], t)
                         for c in coef])  # fmt: skip

    m = 5
    knots = np.linspace(0.0, 1.0, m)
    P = np.column_stack([poly(t) for t in knots])
    D1 = np.column_stack([poly(t, 1) for t in knots])
    D2 = np.column_stack([poly(t, 2) for t in knots])
    f = hermite_curve(m)
    for t in rng.uniform(0.0, 1.0, 25):
        out = f(t=t, points=P, d1=D1, d2=D2)
        np.testing.assert_allclose(np.array(out["point"]).ravel(), poly(t), atol=1e-12)
        np.testing.assert_allclose(np.array(out["d_point"]).ravel(), poly(t, 1), atol=1e-10)
        np.testing.assert_allclose(np.array(out["dd_point"]).ravel(), poly(t, 2), atol=1e-8)


SHAPES = {
    "circle": (Circle(0.05), 0.3),
    "ellipse": (Ellipse(0.12, 0.08), 0.95),  # across the seam s = 0
    "superellipse": (SuperEllipse(0.06, 0.04, 4.0), 0.2),
    "rounded rectangle, flat edge": (Polygon.rectangle(0.1, 0.06, 0.01), 0.03),
    "spline": (SplineShape.from_points(np.column_stack([
        0.05 * np.cos(np.linspace(0, 2 * np.pi, 40, endpoint=False)) * (1 + 0.1 * np.cos(
            2 * np.linspace(0, 2 * np.pi, 40, endpoint=False))),
        0.04 * np.sin(np.linspace(0, 2 * np.pi, 40, endpoint=False))])), 0.6),
}  # fmt: skip


@pytest.mark.parametrize("name", list(SHAPES))
def test_patch_curve_matches_the_exact_boundary_of_the_shape(name):
    shape, s0 = SHAPES[name]
    centroid = np.array([0.003, -0.002])
    patch = ContactPatch(shape, centroid, s0 - 0.04, s0 + 0.04, 9)
    worst = np.zeros(3)
    for t in np.linspace(0.0, 1.0, 41):
        p, n, kappa, _ = _curve_at(patch, t)
        ref = shape.point_at(np.atleast_1d(patch.s_at(t)))
        kappa_ref = ref.curvature[0]
        worst = np.maximum(worst, [np.linalg.norm(p - (ref.points[0] - centroid)),
                                   np.linalg.norm(n - ref.normals[0]),
                                   abs(kappa - kappa_ref) / max(1.0, abs(kappa_ref))])  # fmt: skip
    # analytic shapes: the O(h⁶) interpolation is near rounding; a cubic spline is only
    # C² (its curvature has kinks at its own knots), so the patch converges slower there
    tol = (1e-7, 1e-4, 1e-2) if name == "spline" else (1e-9, 1e-6, 1e-4)
    assert np.all(worst < tol), worst  # point [m], normal [-], curvature (relative)


def test_patch_derivative_matches_central_differences_of_the_shape():
    shape = Ellipse(0.12, 0.08)
    patch = ContactPatch(shape, np.zeros(2), 0.10, 0.18, 9)
    h = 1e-6
    for t in (0.13, 0.5, 0.77):
        _, _, _, d1 = _curve_at(patch, t)
        fd = (shape.point_at(np.atleast_1d(patch.s_at(t + h))).points[0]
              - shape.point_at(np.atleast_1d(patch.s_at(t - h))).points[0]) / (2 * h)  # fmt: skip
        np.testing.assert_allclose(d1, fd, rtol=1e-5)


def test_patch_positions_round_trip_across_the_seam():
    patch = ContactPatch(Circle(0.05), np.zeros(2), -0.05, 0.05, 5)
    t = np.linspace(0.0, 1.0, 11)
    s = patch.s_at(t)
    assert np.all((s >= 0) & (s < 1))
    np.testing.assert_allclose(patch.t_of(s), t, atol=1e-12)


def test_patches_stop_before_corners_and_refuse_to_start_on_one():
    square = Polygon.rectangle(0.1, 0.1)  # sharp corners
    with pytest.warns(ExcludedSamplesWarning, match="4 are sharp corners"):
        corners = square.sample(400)
    s_corner = float(corners.s[np.flatnonzero(corners.kind == "corner")[0]])
    patch = ContactPatch.around(square, np.zeros(2), s_corner + 0.05, 0.1, 9)
    fine = square.point_at(np.mod(np.linspace(patch.s_start, patch.s_end, 500), 1.0))
    assert np.all(fine.kind == "flat")
    assert patch.s_start > s_corner - 1e-12
    with pytest.raises(ModelError, match="corner"):
        ContactPatch(square, np.zeros(2), s_corner - 0.01, s_corner + 0.01, 9)
    with pytest.raises(ModelError, match="corner"):
        ContactPatch.around(square, np.zeros(2), s_corner, 0.05, 9)


def test_bad_patches_and_options_are_rejected_with_a_clear_error():
    _, problem, comb = whole_arm_ellipse()
    with pytest.raises(ModelError, match="knots"):
        ContactPatch(Circle(0.05), np.zeros(2), 0.0, 0.1, 1)
    with pytest.raises(ModelError, match="s_end - s_start"):
        ContactPatch(Circle(0.05), np.zeros(2), 0.2, 0.1)
    with pytest.raises(ModelError, match="window"):
        PlanOptions(samples=12, window=0.0)
    nlp = ContactSearchNLP(problem, NLPOptions(stability="none"), knots=5)
    with pytest.raises(ModelError, match="2 patches"):
        nlp.solve(comb, [ContactPatch(Ellipse(0.12, 0.08), np.zeros(2), 0.0, 0.1, 5)])
    with pytest.raises(ModelError, match="5"):
        nlp.solve(comb, [ContactPatch(Ellipse(0.12, 0.08), np.zeros(2), 0.0, 0.1, 9)] * 2)


@pytest.fixture(scope="module")
def ellipse_task():
    _, problem, _ = whole_arm_ellipse()
    scenario = ObjectScenario.from_shape("ellipse", Ellipse(0.12, 0.08), POSE, density=950.0,
                                         thickness=0.06, gravity=(0.0, -9.81))  # fmt: skip
    return problem, scenario, problem.model.topology.dimension_nominal


def _plan(problem, scenario, dims, stability, mode, **kw):
    options = NLPOptions(stability=stability, omega0=900.0, ipopt=(("max_iter", 100),))
    planner = Planner(build_nlp(problem, options), PlanOptions(samples=12, mode=mode, **kw))
    return planner, planner.plan(scenario, dims, free=FREE)


def test_without_stability_the_contacts_slide_to_the_least_norm_split_of_the_weight(
    ellipse_task,
):
    problem, scenario, dims = ellipse_task
    weight = scenario.mass * 9.81  # [N]
    _, discrete = _plan(problem, scenario, dims, "none", "discrete")
    _, cont = _plan(problem, scenario, dims, "none", "continuous", multistart=1)
    assert discrete.success and cont.success
    least = weight**2 / 2  # F_1 = F_2 = W/2, vertical: the least Σ|F|² of any grasp
    assert discrete.best.total_force > least * (1 + 1e-3)  # the samples cannot reach it
    np.testing.assert_allclose(cont.best.total_force, least, rtol=1e-6)
    forces = cont.best.result.forces  # on the object, world frame [N]
    np.testing.assert_allclose(forces, [[0.0, weight / 2]] * 2, atol=1e-3 * weight)
    p = cont.best.geometry.points  # vertical forces balance moments only if x1 = −x2
    assert abs(p[0, 0] + p[1, 0]) < 1e-4
    exact = scenario.shape.point_at(cont.best.s)  # the grasp is on the true boundary
    np.testing.assert_allclose(p, exact.points - scenario.centroid, atol=1e-12)


@pytest.mark.slow
def test_continuous_optimum_is_no_worse_than_a_fine_grid_of_fixed_contacts(ellipse_task):
    problem, scenario, dims = ellipse_task
    planner, discrete = _plan(problem, scenario, dims, "criterion", "discrete")
    _, cont = _plan(problem, scenario, dims, "criterion", "continuous", multistart=1)
    assert cont.success and cont.best.combination == -1
    best = cont.best
    assert best.total_force < discrete.best.total_force * (1 - 1e-3)
    assert_within_limits(problem, best.result.point)
    # the ordinary NLP with the contacts fixed on a grid around the optimum (exact
    # Hessian: with L-BFGS and 100 iterations most of these solves stop early)
    fixed = build_nlp(problem, NLPOptions(stability="criterion", omega0=900.0, ipopt=(
        ("hessian_approximation", "exact"), ("mu_strategy", "adaptive"))))  # fmt: skip
    lo, hi = planner.bounds(dims, FREE)
    outline = scenario.outline(problem.outline_samples)
    step, values = 2e-3, []
    for d1 in (-2, -1, 0, 1, 2):
        for d2 in (-2, -1, 0, 1, 2):
            s = np.mod(best.s + step * np.array([d1, d2]), 1.0)
            b = scenario.shape.point_at(s)
            geometry = type(best.geometry)(b.points - scenario.centroid, b.normals, b.curvature)
            comb = scenario.combination(geometry, outline, best.result.dn, best.result.slopes)
            r = fixed.solve(comb, lo, hi, dims0=best.result.dims, q_g0=best.result.q_g,
                            gains0=best.result.gains)  # fmt: skip
            if r.success:
                values.append(float(np.sum(r.f_n**2 + r.f_t**2)))
    assert len(values) >= 20
    assert best.total_force <= min(values) * (1 + 1e-6)
    assert min(values) <= best.total_force * (1 + 1e-3)  # the grid's centre is the optimum
    assert math.isnan(best.force_bound)
