"""Tests of codesign.maps: gain-space stability maps and grasp-region extraction.

References that are not the code under test: a per-point loop through
``model.linearize`` (AD at the set gains) with the criterion and
``numpy.linalg.eigvals`` of the state matrix; a 2-DoF toy whose matrices are all
``xI + yĴ`` (≅ complex numbers), so its criterion quantities and eigenvalues are
closed forms; an independent minimiser of the skew norm; brute-force flood fills
of periodic masks; for the framed ranges, the whole-arm paper's demo design (the co-design
NLP's solution, as in ``tests/test_seed000.py``) with its criterion from
``sqrtm(D)``/SVD and its stability from the eigenvalues of ``A``, and the toy's
closed-form edges.
"""

from __future__ import annotations

from collections import deque
from dataclasses import replace
from fractions import Fraction

import numpy as np
import pytest
import scipy.linalg
from problems import RUBBER, random_grasp, whole_arm_ellipse
from scipy.optimize import brentq, minimize_scalar

import gripper_topologies
from codesign.maps import (
    AffineGains,
    FramedRanges,
    affine_gains,
    auto_range,
    framed_ranges,
    gain_grid,
    gain_section,
    gain_units,
    robustness,
    search_range,
    stable_arcs,
    stable_regions,
    sweep,
)
from codesign.model import GraspModel
from codesign.stability import criterion

J = np.array([[0.0, -1.0], [1.0, 0.0]])
NAMES = ("kps", "kpas", "kds", "kdas")
MODELS = {
    name: GraspModel(gripper_topologies.load(name), RUBBER)
    for name in ("whole_arm_2r", "whole_arm_3r", "parallel_jaw")
}


def _design(model, seed, gains=(2000.0, 0.0, 100.0, 0.0), slopes=None):
    """A balanced random grasp of ``model`` with the given scalar gains."""
    point = random_grasp(model, np.random.default_rng(seed), slopes=slopes)
    return replace(point, gains=np.array(gains, dtype=float))


def _reference(model, point, gains):
    """Criterion and σ of one gain vector: AD linearisation at those gains, eigvals of A."""
    lin = model.linearize(replace(point, gains=np.asarray(gains, dtype=float)))
    lam = np.linalg.eigvals(lin.A)
    return criterion(lin.D, lin.Kp, lin.Kd), -np.max(lam.real), np.max(np.abs(lam))


def _toy(m=1.0, k=60.0, c=30.0, b=5.0, gains=(0.0, 0.0, 0.0, 0.0)):
    """2-DoF system ``m q'' + (b I + kds I + kdas Ĵ) q' + ((k + kps) I + (c + kpas) Ĵ) q = 0``."""
    eye, zero = np.eye(2), np.zeros((2, 2))
    return AffineGains(
        D=m * eye,
        Kp0=k * eye + c * J,
        Kd0=b * eye,
        Kp_basis=[eye, J, zero, zero],
        Kd_basis=[zero, zero, eye, J],
        gain_names=NAMES,
        gains=gains,
        gain_units=("N*m/rad", "N*m/rad", "N*m*s/rad", "N*m*s/rad"),
        label="toy",
    )


def _toy_closed_form(m, k, c, b, kps, kpas, kds, kdas):
    """α, β, γ, δ, margin, σ and the exact stability test of the toy (complex quadratics).

    ``xI + yĴ`` acts as ``x ± iy`` on the eigenvectors ``(1, ∓i)`` of Ĵ, so the
    modes solve ``m λ² + (B ± iE) λ + (K ± iC) = 0``.
    """
    K, C, B, E = k + kps, c + kpas, b + kds, kdas
    alpha, beta, gamma, delta = K / m, B / m, np.abs(C) / m, np.abs(E) / m
    margin = 1 - (gamma**2 + beta * gamma * delta) / (alpha * beta**2)
    roots = []
    for sign in (1, -1):
        a1, a0 = (B + sign * 1j * E) / m, (K + sign * 1j * C) / m
        disc = np.sqrt(a1**2 - 4 * a0 + 0j)
        roots += [(-a1 + disc) / 2, (-a1 - disc) / 2]
    sigma = -np.max(np.real(roots), axis=0)
    # docs/theory/stability.rst: s² + (a1 + i b1)s + (a0 + i b0) is Hurwitz iff a1 > 0, a1²a0 +
    # a1b1b0 − b0² > 0
    a1, b1, a0, b0 = B / m, E / m, K / m, C / m
    hurwitz = a1**2 * a0 + a1 * b1 * b0 - b0**2
    return alpha, beta, gamma, delta, margin, sigma, hurwitz


# ---------------------------------------------------------------------------
# the vectorised map against independent references
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(MODELS))
@pytest.mark.parametrize("axes", [("kps", "kdas"), ("kpas", "kds")])
def test_vectorised_section_equals_per_point_linearisation_and_eigenvalues(name, axes):
    model = MODELS[name]
    point = _design(model, 3, gains=(800.0, 40.0, 30.0, 5.0))
    gmap = gain_section(model, point, axes=axes, resolution=(7, 9), robust_resolution=5)
    rng = np.random.default_rng(0)
    cols = [model.controller.gain_names.index(a) for a in axes]
    for i, j in zip(rng.integers(0, 7, 5), rng.integers(0, 9, 5), strict=True):
        gains = np.array(point.gains)
        gains[cols] = gmap.values[0][i], gmap.values[1][j]
        ref, sigma, radius = _reference(model, point, gains)
        for field in ("alpha", "beta", "gamma", "delta"):
            np.testing.assert_allclose(getattr(gmap, field)[i, j], getattr(ref, field), rtol=1e-9)
        np.testing.assert_allclose(gmap.margin[i, j], ref.margin, rtol=1e-9, atol=1e-9)
        assert gmap.certified[i, j] == ref.certified
        np.testing.assert_allclose(gmap.decay_rate[i, j], sigma, rtol=1e-9, atol=1e-10 * radius)


def _exact_margin(Kp: np.ndarray, Kd: np.ndarray) -> Fraction:
    """The criterion margin of ``D = I``, ``Kp = [[p, s - a], [s + a, p]]``, ``Kd = b I``, exactly.

    Rational arithmetic on the float entries: α = p − |s|, γ = |a| (a 2 × 2 skew
    matrix's norm), β = b, δ = 0, so m = 1 − γ²/(α β²).
    """
    assert Kp[0, 0] == Kp[1, 1] and Kd[0, 1] == Kd[1, 0] == 0 and Kd[0, 0] == Kd[1, 1]
    p, s = Fraction(Kp[0, 0]), (Fraction(Kp[0, 1]) + Fraction(Kp[1, 0])) / 2
    a, b = (Fraction(Kp[1, 0]) - Fraction(Kp[0, 1])) / 2, Fraction(Kd[0, 0])
    return 1 - a * a / ((p - abs(s)) * b * b)


def test_certified_cells_are_certified_after_rounding_and_indeterminate_ones_are_not():
    # a stiff direction (eigenvalue 2e8 beside 1) makes α's rounding bound ~1e-7,
    # while the design's margin is ~1e-9: float64 cannot tell there
    big, gamma = 1e8, np.sqrt(1.0 - 1e-9)
    aff = AffineGains(
        D=np.eye(2), Kp0=big * np.ones((2, 2)) + gamma * J, Kd0=np.zeros((2, 2)),
        Kp_basis=np.array([np.eye(2), np.zeros((2, 2))]),
        Kd_basis=np.array([np.zeros((2, 2)), np.eye(2)]),
        gain_names=("kp", "kd"), gains=np.array([1.0, 1.0]),
    )  # fmt: skip
    box = (1 - 1e-6, 1 + 1e-6)
    gmap = gain_section(aff, None, ("kp", "kd"), ranges=(box, box), resolution=5,
                        robust_resolution=5)  # fmt: skip
    exact = np.empty(gmap.shape, dtype=object)
    for i, kp in enumerate(gmap.values[0]):
        for j, kd in enumerate(gmap.values[1]):
            Kp, Kd = aff.Kp0 + kp * np.eye(2), aff.Kd0 + kd * np.eye(2)
            exact[i, j] = _exact_margin(Kp, Kd)
            verdict = criterion(aff.D, Kp, Kd).verdict  # the per-point sound verdict
            assert gmap.certified[i, j] == (verdict == "certified"), (i, j)
            assert gmap.indeterminate[i, j] == (verdict == "indeterminate"), (i, j)
    assert all(exact[gmap.certified] > 0), "a certified cell must be stable after rounding"
    assert gmap.certified.any() and gmap.indeterminate.any()
    assert not np.any(gmap.certified & gmap.indeterminate)
    # the former 2-DoF stand-in (D = I, αI + γĴ, βI + δĴ of the float quantities) ignores
    # their rounding: it certifies cells whose exact margin is within it of 0
    eye = np.eye(2)
    q = {f: getattr(gmap, f)[..., None, None] for f in ("alpha", "beta", "gamma", "delta")}
    stand_in = criterion(eye, q["alpha"] * eye + q["gamma"] * J,
                         q["beta"] * eye + q["delta"] * J).certified  # fmt: skip
    dropped = stand_in & gmap.indeterminate
    assert dropped.any()
    assert all(abs(float(m)) < 1e-6 for m in exact[dropped])
    assert gmap.to_dataset().attrs["indeterminate_points"] == int(gmap.indeterminate.sum())


@pytest.mark.parametrize(
    ("structure", "axes"), [("diagonal", ("kp_1", "kd_0")), ("full", ("kp_s_01", "kp_as_01"))]
)
def test_sections_of_other_controller_structures_equal_the_per_point_loop(structure, axes):
    model = GraspModel(gripper_topologies.load("whole_arm_2r"), RUBBER, structure)
    point = random_grasp(model, np.random.default_rng(6))
    gmap = gain_section(model, point, axes=axes, resolution=(5, 6), robust_resolution=5)
    assert gmap.units == ("N*m/rad", "N*m*s/rad" if structure == "diagonal" else "N*m/rad")
    cols = [model.controller.gain_names.index(a) for a in axes]
    for i, j in ((0, 0), (4, 5), (2, 3)):
        gains = np.array(point.gains)
        gains[cols] = gmap.values[0][i], gmap.values[1][j]
        ref, sigma, radius = _reference(model, point, gains)
        np.testing.assert_allclose(gmap.margin[i, j], ref.margin, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(gmap.alpha[i, j], ref.alpha, rtol=1e-9)
        np.testing.assert_allclose(gmap.gamma[i, j], ref.gamma, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(gmap.decay_rate[i, j], sigma, rtol=1e-9, atol=1e-10 * radius)


def test_four_dimensional_grid_equals_per_point_linearisation():
    model = MODELS["whole_arm_2r"]
    point = _design(model, 5, gains=(900.0, 20.0, 60.0, 3.0))
    grid = gain_grid(model, point, resolution=(3, 4, 3, 5), robust_resolution=5)
    assert grid.axes == NAMES and grid.shape == (3, 4, 3, 5)
    rng = np.random.default_rng(1)
    for _ in range(4):
        cell = tuple(int(rng.integers(0, n)) for n in grid.shape)
        gains = [grid.values[a][cell[a]] for a in range(4)]
        ref, sigma, radius = _reference(model, point, gains)
        np.testing.assert_allclose(grid.margin[cell], ref.margin, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(grid.gamma[cell], ref.gamma, rtol=1e-9)
        np.testing.assert_allclose(grid.decay_rate[cell], sigma, rtol=1e-9, atol=1e-10 * radius)


def test_toy_section_matches_the_closed_form_criterion_and_eigenvalues():
    m, k, c, b = 1.5, 60.0, 30.0, 5.0
    aff = _toy(m, k, c, b, gains=(10.0, -30.0, 1.0, 0.0))
    gmap = gain_section(aff, None, ranges=((-110.0, 50.0), (-25.0, 25.0)), resolution=(33, 21))
    kpas, kdas = np.meshgrid(*gmap.values, indexing="ij")
    alpha, beta, gamma, delta, margin, sigma, hurwitz = _toy_closed_form(
        m, k, c, b, 10.0, kpas, 1.0, kdas
    )
    for field, ref in zip(
        ("alpha", "beta", "gamma", "delta"), (alpha, beta, gamma, delta), strict=True
    ):
        np.testing.assert_allclose(getattr(gmap, field), ref, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(gmap.margin, margin, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(gmap.decay_rate, sigma, rtol=1e-9, atol=1e-11)
    clear = np.abs(hurwitz) > 1e-6 * np.max(np.abs(hurwitz))
    np.testing.assert_array_equal(gmap.stable[clear], hurwitz[clear] > 0)
    assert 0.05 < gmap.certified.mean() < 0.95 and 0.05 < gmap.stable.mean() < 0.95


# ---------------------------------------------------------------------------
# the published qualitative results (the whole-arm paper §7, docs/theory/codesign.rst)
# ---------------------------------------------------------------------------


def test_toy_criterion_region_is_centred_at_minus_the_skew_part_and_mirror_symmetric():
    c = 50.0  # > b √(k/m) = 38.7: the origin kpas = 0 lies outside the region
    aff = _toy(c=c, gains=(0.0, -c, 0.0, 0.0))
    gmap = gain_section(aff, None, ranges=((-c - 70, -c + 70), (-20.0, 20.0)), resolution=41)
    cert = gmap.certified
    assert 0.05 < cert.mean() < 0.95
    np.testing.assert_array_equal(cert, cert[::-1, :])  # symmetric about kpas = −c, not 0
    np.testing.assert_array_equal(cert, cert[:, ::-1])  # only |kdas| enters
    assert not cert[np.argmin(np.abs(gmap.values[0])), 20]  # kpas = 0 is outside: shifted
    # the exact region carries the signed product δ̃γ̃: point-symmetric, not mirror-symmetric
    stable = gmap.stable
    np.testing.assert_array_equal(stable, stable[::-1, ::-1])
    assert not np.array_equal(stable, stable[:, ::-1])


def test_grasp_criterion_region_is_mirror_symmetric_in_kdas():
    model = MODELS["whole_arm_2r"]
    point = _design(model, 0)
    gmap = gain_section(
        model, point, ranges=((-1500.0, 1500.0), (-150.0, 150.0)), resolution=41,
        robust_resolution=5,
    )  # fmt: skip
    np.testing.assert_array_equal(gmap.values[1], -gmap.values[1][::-1])
    assert 0.005 < gmap.certified.mean() < 0.5
    np.testing.assert_allclose(gmap.margin, gmap.margin[:, ::-1], rtol=1e-10, atol=1e-12)
    np.testing.assert_array_equal(gmap.certified, gmap.certified[:, ::-1])


@pytest.mark.parametrize("skewed", [True, False])
def test_grasp_criterion_region_shifts_along_kpas_with_the_contact_skew_part(skewed):
    model = MODELS["whole_arm_2r"]
    slopes = None if skewed else np.zeros(model.k)  # c = 0: Kp is symmetric (docs/theory/model.rst)
    point = _design(model, 0, slopes=slopes)
    lin0 = model.linearize(replace(point, gains=np.zeros(4)))
    root = np.real(scipy.linalg.inv(scipy.linalg.sqrtm(lin0.D)))

    def gamma(kpas):  # independent: D^-1/2 by sqrtm, spectral norm by numpy
        K = np.array(lin0.Kp)
        K[3:, 3:] += kpas * model.S
        return np.linalg.norm(root @ (K - K.T) / 2 @ root, 2)

    best = minimize_scalar(gamma, bounds=(-1500, 1500), method="bounded", options={"xatol": 1e-8})
    gmap = gain_section(
        model, point, ranges=((-1500.0, 1500.0), (-150.0, 150.0)), resolution=(601, 3),
        robust_resolution=5,
    )  # fmt: skip
    kpas, row = gmap.values[0], gmap.margin[:, 1]  # the kdas = 0 line
    step = kpas[1] - kpas[0]
    assert abs(kpas[np.argmax(row)] - best.x) <= step
    inside = kpas[gmap.certified[:, 1]]
    centre = 0.5 * (inside[0] + inside[-1])
    if skewed:
        assert abs(best.x) > 10 * step  # the best kpas is off the origin …
        assert np.sign(centre) == np.sign(best.x) and abs(centre) > 10 * step  # … and the region
        assert np.sign(best.x) == -np.sign(lin0.Kp[4, 3] - lin0.Kp[3, 4])
    else:
        assert abs(best.x) < 1e-6 and abs(centre) <= step
        np.testing.assert_allclose(row, row[::-1], rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("name", sorted(MODELS))
def test_every_certified_grid_point_is_exactly_stable(name):
    model = MODELS[name]
    sections = (
        (1, ("kpas", "kdas"), ((-1500.0, 1500.0), (-150.0, 150.0))),
        (1, ("kps", "kds"), None),
        (2, ("kps", "kpas"), ((0.0, 6000.0), (-1500.0, 1500.0))),
    )
    for seed, axes, ranges in sections:
        point = _design(model, seed)
        gmap = gain_section(model, point, axes, ranges, resolution=41, robust_resolution=5)
        assert gmap.certified.any(), (seed, axes)
        assert np.all(gmap.decay_rate[gmap.certified] > 0)
    toy = gain_section(_toy(), None, ranges=((-110.0, 50.0), (-25.0, 25.0)), resolution=41)
    assert toy.certified.any() and np.all(toy.decay_rate[toy.certified] > 0)


# ---------------------------------------------------------------------------
# robustness distances and sweeps
# ---------------------------------------------------------------------------


def _first_crossing_loop(model, point, index, values, quantity):
    """Independent loop: the bracket and the interpolated edge of the first sign change."""
    f = []
    for v in values:
        gains = np.array(point.gains)
        gains[index] = v
        ref, sigma, _ = _reference(model, point, gains)
        f.append(ref.margin if quantity == "margin" else sigma)
        if f[-1] <= 0:
            break
    f = np.array(f)
    k = len(f) - 1
    assert f[0] > 0 and f[k] <= 0, "the loop must leave the region within the sweep"
    a, b = values[k - 1], values[k]
    edge = a + f[k - 1] / (f[k - 1] - f[k]) * (b - a) if np.isfinite(f[k]) else 0.5 * (a + b)
    return (min(a, b), max(a, b)), edge


def test_certified_distances_are_the_first_sign_change_of_an_independent_loop():
    model = MODELS["whole_arm_2r"]
    point = _design(model, 0)
    lin0 = model.linearize(replace(point, gains=np.zeros(4)))
    point = replace(point, gains=np.array([2000.0, -(lin0.Kp[4, 3] - lin0.Kp[3, 4]) / 2, 100, 0]))
    v = point.gains[1]
    rob = robustness(model, point, "kpas", extent=(-2500.0, 2500.0), resolution=151)
    assert rob.certified.inside and rob.stable.inside
    for direction, end in (("up", 2500.0), ("down", -2500.0)):
        (lo, hi), edge = _first_crossing_loop(model, point, 1, np.linspace(v, end, 151), "margin")
        distance = getattr(rob.certified, direction)
        assert lo <= v + np.sign(end) * distance <= hi
        np.testing.assert_allclose(distance, abs(edge - v), rtol=1e-9)
        np.testing.assert_allclose(
            getattr(rob.certified, f"{direction}_relative"), distance / abs(v)
        )


def test_stable_distance_is_the_first_sign_change_of_the_eigenvalue_loop():
    model = MODELS["whole_arm_2r"]
    point = _design(model, 0, gains=(50.0, 0.0, 5.0, 0.0))
    rob = robustness(model, point, "kps", extent=(0.0, 100.0), resolution=101)
    assert not rob.certified.inside and rob.certified.down == rob.certified.up == 0.0
    assert rob.stable.inside and rob.stable.up == np.inf  # no edge up to 100 N·m/rad
    (lo, hi), edge = _first_crossing_loop(model, point, 0, np.linspace(50, 0, 101), "decay_rate")
    assert lo <= 50 - rob.stable.down <= hi
    np.testing.assert_allclose(rob.stable.down, 50 - edge, rtol=1e-7)


def test_section_reports_the_robustness_of_its_design_point_on_both_axes():
    aff = _toy(c=30.0, gains=(0.0, -30.0, 0.0, 0.0))
    gmap = gain_section(aff, None, ranges=((-100, 40), (-20, 20)), resolution=11)
    (r_kpas, r_kdas) = gmap.robustness
    assert (r_kpas.gain, r_kdas.gain) == ("kpas", "kdas")
    # closed form at kdas = 0: certified and stable iff |c + kpas| < b √(k/m) = 5√60
    edge = 5 * np.sqrt(60.0)
    for e in (r_kpas.certified, r_kpas.stable):
        np.testing.assert_allclose([e.down, e.up], [edge, edge], rtol=1e-5)
    assert r_kdas.certified.down == r_kdas.certified.up  # |kdas| only
    assert np.isnan(r_kdas.certified.up_relative)  # design value 0: no relative distance


def test_sweep_sign_changes_are_at_the_closed_form_edges():
    m, k, c, b = 1.0, 60.0, 30.0, 5.0
    sw = sweep(_toy(m, k, c, b), None, "kpas", np.linspace(-120.0, 60.0, 2001))
    edges = -c + np.array([-1.0, 1.0]) * b * np.sqrt(k / m)  # γ² = αβ² and a1²a0 = b0²
    np.testing.assert_allclose(sw.sign_changes("margin"), edges, atol=1e-4)
    np.testing.assert_allclose(sw.sign_changes("decay_rate"), edges, atol=1e-4)
    assert sw.unit == "N*m/rad" and sw.design_value == 0.0


# ---------------------------------------------------------------------------
# framed ranges: the toy's closed forms, the fall-backs, the whole-arm paper's demo design
# ---------------------------------------------------------------------------


@pytest.mark.slow
def test_framed_ranges_of_the_toy_are_its_closed_form_edges_widened_by_the_margin():
    m, k, c, b = 1.0, 60.0, 30.0, 5.0
    kps, kpas, kds = 10.0, -20.0, 1.0
    aff = _toy(m, k, c, b, gains=(kps, kpas, kds, 0.0))
    K, C, B = k + kps, c + kpas, b + kds  # closed forms at kdas = 0 (kpas) and kpas = −20 (kdas)
    kpas_edges = -c + np.array([-1.0, 1.0]) * B * np.sqrt(K / m)  # γ² = αβ², and a1²a0 = b0²
    kdas_edge = (K * B**2 - C**2) / (B * abs(C))  # γ² + βγδ = αβ² (m = 1)
    w = kpas_edges[1] - kpas_edges[0]
    kpas_frame = kpas_edges + np.array([-0.25, 0.25]) * w
    fr = framed_ranges(aff, None, ("kpas", "kdas"), which="certified", margin=0.25, fill=0.0)
    assert isinstance(fr, FramedRanges) and len(fr) == 2 and tuple(fr) == fr.ranges
    assert fr.region == "certified" and fr.fallback == (False, False) and fr.crop == (1.0, 1.0)
    assert fr.units == ("N*m/rad", "N*m*s/rad")
    np.testing.assert_allclose(fr.ranges[0], kpas_frame, rtol=1e-6)
    np.testing.assert_allclose(fr.ranges[1], np.array([-1.5, 1.5]) * kdas_edge, rtol=1e-6)
    # exact: a1²a0 + a1 b1 b0 − b0² > 0 with b1 b0 = kdas·C: kdas > 0 (same sign as C = 10)
    # never destabilises, kdas < −kdas_edge does; so no stable edge above
    fr = framed_ranges(aff, None, ("kpas", "kdas"), which="stable", margin=0.25, fill=0.0)
    assert fr.region == "stable" and fr.fallback == (False, True)
    np.testing.assert_allclose(fr.ranges[0], kpas_frame, rtol=1e-6)
    hi = auto_range(aff, "kdas")[1]
    np.testing.assert_allclose(fr.ranges[1], (-kdas_edge - 0.25 * (hi + kdas_edge), hi), rtol=1e-6)
    # two thirds of each axis is in the region, but the region is a cross (its kdas-extent
    # collapses off kpas = −20), so it fills less than (2/3)² of the frame …
    fr = framed_ranges(aff, None, ("kpas", "kdas"), fill=0.0)
    gmap = gain_section(aff, None, ranges=fr, resolution=121)
    assert gmap.framing is fr and gmap.range_sources == fr.sources
    np.testing.assert_allclose([gmap.values[0][[0, -1]], gmap.values[1][[0, -1]]], fr.ranges)
    assert 0.1 < gmap.certified.mean() < 0.25
    # … and the default crops the second axis about the design until it fills 30 %
    fr = framed_ranges(aff, None, ("kpas", "kdas"))
    np.testing.assert_allclose(fr.ranges[0], kpas_frame, rtol=1e-6)
    assert fr.crop[0] == 1.0 and fr.crop[1] < 1.0 and fr.fill >= 0.3
    np.testing.assert_allclose(fr.ranges[1], np.array([-1.5, 1.5]) * kdas_edge * fr.crop[1])
    assert "cropped" in fr.sources[1]
    assert gain_section(aff, None, ranges=fr, resolution=121).certified.mean() >= 0.27


def test_framed_ranges_fall_back_to_auto_range_where_no_edge_is_found():
    m, k, c, b = 1.0, 60.0, 30.0, 5.0
    aff = _toy(m, k, c, b, gains=(10.0, -20.0, 1.0, 0.0))
    fr = framed_ranges(aff, None, ("kps", "kds"), fill=0.0, span=(1.0, 3.0))
    # more stiffness or damping never leaves the region: no edge above, so the upper
    # ends are auto_range's (with each axis's span), the lower ends the closed forms
    C, B, K = 10.0, 6.0, 70.0
    low = (C**2 / B**2 - k, C / np.sqrt(K) - b)  # α β² = γ² along kps and along kds
    for i, (name, span) in enumerate((("kps", 1.0), ("kds", 3.0))):
        hi = auto_range(aff, name, span)[1]
        np.testing.assert_allclose(fr.ranges[i], (low[i] - 0.25 * (hi - low[i]), hi), rtol=1e-6)
        assert fr.fallback[i] and "none above" in fr.sources[i]
        assert fr.robustness[i].certified.up == np.inf
    # at kpas = −c the skew part vanishes: kdas never leaves the region either way
    centred = _toy(m, k, c, b, gains=(10.0, -c, 1.0, 0.0))
    fr = framed_ranges(centred, None, ("kpas", "kdas"), fill=0.0)
    assert fr.ranges[1] == auto_range(centred, "kdas") and fr.fallback == (False, True)
    assert "no certified edge" in fr.sources[1]
    # a design in neither region: every range is auto_range's
    lost = _toy(m, k, c, b, gains=(0.0, 200.0, 0.0, 0.0))
    fr = framed_ranges(lost, None, ("kpas", "kdas"))
    assert fr.region == "none" and fr.fallback == (True, True) and np.isnan(fr.fill)
    assert fr.ranges == (auto_range(lost, "kpas"), auto_range(lost, "kdas"))
    for r in fr.ranges:
        assert np.all(np.isfinite(r)) and r[0] < r[1]


def test_framed_ends_that_reach_the_gain_bounds_end_a_tenth_of_their_width_past_them():
    m, k, c, b = 1.0, 60.0, 30.0, 5.0
    kps, kpas, kds = 10.0, -20.0, 1.0
    aff = _toy(m, k, c, b, gains=(kps, kpas, kds, 0.0))
    B, K = b + kds, k + kps
    edges = -c + np.array([-1.0, 1.0]) * B * np.sqrt(K / m)  # closed form, as above
    lo, hi = edges + np.array([-0.25, 0.25]) * (edges[1] - edges[0])  # the unbounded frame
    # the lower end (−105.3) runs past the bound −60: it ends 10 % of the width (120) below
    # it; the upper end (45.3) is inside the bounds and is kept
    bounds = ((-60.0, 60.0), (-1.0, 1.0))
    fr = framed_ranges(aff, None, ("kpas", "kdas"), which="stable", fill=0.0, bounds=bounds)
    np.testing.assert_allclose(fr.ranges[0], (-60.0 - 12.0, hi), rtol=1e-9)
    # along kdas the frame runs past both bounds: each end 10 % of the width (2) beyond
    np.testing.assert_allclose(fr.ranges[1], (-1.2, 1.2), rtol=1e-12)
    assert fr.clipped == (True, True) and fr.bounds == bounds and fr.bound_margin == 0.1
    assert all("gain bounds" in text for text in fr.sources)
    assert fr.robustness[0].value == kpas  # the design is inside every range
    assert lo < -72.0 and hi < 60.0  # (so the lower end did move, the upper did not)
    # bounds that contain the frame change nothing; an open end is never clipped
    wide = framed_ranges(aff, None, ("kpas", "kdas"), which="stable", fill=0.0,
                         bounds=((-1e3, 1e3), (-np.inf, np.inf)))  # fmt: skip
    plain = framed_ranges(aff, None, ("kpas", "kdas"), which="stable", fill=0.0)
    assert wide.ranges == plain.ranges and wide.clipped == (False, False)
    # the section records its bounds, and the results file gets them as attributes
    gmap = gain_section(aff, None, frame="stable", bounds=bounds, resolution=9)
    assert gmap.bounds == bounds
    attrs = gmap.to_dataset().attrs
    np.testing.assert_array_equal(attrs["gain_bounds_kpas"], [-60.0, 60.0])
    assert attrs["range_clipped_kdas"] and attrs["frame_which"] == "stable"
    auto = gain_section(aff, None, frame="auto", bounds=bounds, resolution=9)
    assert auto.bounds == bounds and auto.values[0][0] == auto_range(aff, "kpas")[0]
    for bad, match in (([(1.0, -1.0), None], "lo < hi"), ([(0.0, 1.0)], "2 \\(lo, hi\\) pairs"),
                       ([("a", 1.0), None], "bounds of gain 'kpas'")):  # fmt: skip
        with pytest.raises(ValueError, match=match):
            framed_ranges(aff, None, bounds=bad)
    with pytest.raises(ValueError, match="bound_margin"):
        framed_ranges(aff, None, bounds=bounds, bound_margin=-0.1)


def test_a_design_the_criterion_does_not_certify_is_framed_on_its_exactly_stable_region():
    # C = 30, E = 10: criterion 25·60 − 5·|C||E| − C² < 0, but the exact test
    # a1²a0 + a1 b1 b0 − b0² = 1500 + 1500 − 900 > 0 (same-sign skew parts help)
    aff = _toy(gains=(0.0, 0.0, 0.0, 10.0))
    fr = framed_ranges(aff, None, ("kpas", "kdas"))
    assert fr.which == "certified" and fr.region == "stable"
    assert all(s.startswith("the design is not certified") for s in fr.sources)
    gmap = gain_section(aff, None, resolution=41)
    assert gmap.framing.region == "stable" and gmap.stable.mean() >= 0.25


def test_per_axis_spans_set_each_automatic_range():
    aff = _toy(gains=(10.0, 3.0, 1.0, 0.0))
    gmap = gain_section(aff, None, ("kpas", "kds"), resolution=5, span=(1.0, 3.0), frame="auto")
    assert (gmap.values[0][0], gmap.values[0][-1]) == auto_range(aff, "kpas", 1.0) == (-13.0, 13.0)
    assert (gmap.values[1][0], gmap.values[1][-1]) == auto_range(aff, "kds", 3.0) == (0.0, 31.0)
    assert gmap.range_sources == ("auto_range (span 1)", "auto_range (span 3)")
    mixed = gain_section(aff, None, ("kpas", "kds"), ranges=((-5.0, 5.0), None), resolution=5)
    assert mixed.range_sources[0] == "explicit" and mixed.values[0][0] == -5.0
    assert mixed.framing.sources[1].startswith("certified edge")
    assert search_range(aff, "kps", 2.0) == (-10.0, 30.0)  # auto_range's rule without the cut
    assert auto_range(aff, "kps", 2.0) == (0.0, 30.0)
    for bad in ((1.0,), (1.0, -2.0), (1.0, np.inf)):
        with pytest.raises(ValueError, match="span"):
            gain_section(aff, None, span=bad)
    with pytest.raises(ValueError, match="frame"):
        gain_section(aff, None, frame="tight")
    with pytest.raises(ValueError, match="which"):
        framed_ranges(aff, None, which="exact")
    with pytest.raises(ValueError, match="margin"):
        framed_ranges(aff, None, margin=-0.1)
    with pytest.raises(ValueError, match="fill"):
        framed_ranges(aff, None, fill=1.0)
    with pytest.raises(ValueError, match="kpas"):
        framed_ranges(aff, None, search=((1.0, -1.0), None))
    with pytest.raises(ValueError, match="frame the axes"):
        gain_section(aff, None, ("kps", "kds"), ranges=framed_ranges(aff, None))


@pytest.fixture(scope="module")
def demo():
    """The whole-arm paper's demo design: the whole-arm ellipse solved by the co-design NLP."""
    from codesign.nlp import NLPOptions, build_nlp

    model, problem, comb = whole_arm_ellipse()
    nlp = build_nlp(problem, NLPOptions(stability="criterion", omega0=900.0))
    cell_lo = np.array([0.45, 0.45, 0.0, 0.0, 0.0, 0.0])
    cell_hi = np.array([0.80, 0.80, 0.45, 0.45, 0.0, 0.0])
    result = nlp.solve(comb, cell_lo, cell_hi)
    assert result.success, result.message
    return model, result.point


def _demo_line(model, point, gain, quantity):
    """Margin (criterion by sqrtm/SVD) or σ (eigenvalues of A) along one gain, from the model."""
    j = model.controller.gain_names.index(gain)

    def f(value):
        gains = np.array(point.gains)
        gains[j] = value
        lin = model.linearize(replace(point, gains=gains))
        if quantity == "sigma":
            return -np.max(np.linalg.eigvals(lin.A).real)
        W = np.linalg.inv(np.real(scipy.linalg.sqrtm(lin.D)))
        P, Q = W @ lin.Kp @ W, W @ lin.Kd @ W
        alpha = np.linalg.eigvalsh((P + P.T) / 2).min()
        beta = np.linalg.eigvalsh((Q + Q.T) / 2).min()
        gamma, delta = np.linalg.norm((P - P.T) / 2, 2), np.linalg.norm((Q - Q.T) / 2, 2)
        if alpha <= 0 or beta <= 0:
            return -1.0
        return 1 - (gamma**2 + beta * gamma * delta) / (alpha * beta**2)

    return f, float(point.gains[j])


def _interval(f, v, lo, hi, n):
    """The interval around ``v`` where ``f > 0`` on a grid over [lo, hi], edges by brentq."""
    grid = np.linspace(lo, hi, n)
    inside = np.array([f(x) > 0 for x in grid])
    k = int(np.searchsorted(grid, v))
    below = np.flatnonzero(~inside[:k])
    above = np.flatnonzero(~inside[k:])
    assert f(v) > 0 and below.size and above.size, "the interval must end within [lo, hi]"
    a, b = below[-1], k + above[0]
    return brentq(f, grid[a], grid[a + 1], xtol=1e-9), brentq(f, grid[b - 1], grid[b], xtol=1e-9)


@pytest.mark.slow
def test_default_sections_of_the_seed000_demo_design_frame_its_certified_region(demo):
    model, point = demo
    before = gain_section(model, point, ("kpas", "kdas"), frame="auto", robust_resolution=5)
    assert before.certified.mean() < 0.05  # the gain-only rule: a sliver of the frame
    f, v = _demo_line(model, point, "kpas", "margin")
    a, b = _interval(f, v, -1500.0, 1500.0, 61)  # the certified kpas interval, independently
    for axes in (("kpas", "kdas"), ("kps", "kds")):
        gmap = gain_section(model, point, axes)
        assert 0.25 <= gmap.certified.mean() <= 0.8, axes  # legible, and its edges in view
        assert not gmap.certified[0, 0], axes
        for values in gmap.values:
            assert np.all(np.isfinite(values))
    gmap = gain_section(model, point, ("kpas", "kdas"))
    lo, hi = gmap.values[0][[0, -1]]
    assert lo < a and b < hi and (b - a) >= 0.5 * (hi - lo)  # the whole band, with room
    rob = gmap.robustness[0].certified
    np.testing.assert_allclose([v - rob.down, v + rob.up], [a, b], rtol=1e-4)


@pytest.mark.slow
def test_stable_framing_of_the_seed000_demo_design_contains_the_eigenvalue_stable_interval(demo):
    model, point = demo
    fr = framed_ranges(model, point, ("kpas", "kdas"), which="stable")
    f, v = _demo_line(model, point, "kpas", "sigma")
    a, b = _interval(f, v, -6e4, 6e4, 121)  # σ from numpy's eigenvalues of A along kpas
    lo, hi = fr.ranges[0]
    assert lo < a and b < hi and abs(a) > 5e3 and b > 5e3
    np.testing.assert_allclose([lo, hi], [a - 0.25 * (b - a), b + 0.25 * (b - a)], rtol=1e-4)
    certified = framed_ranges(model, point, ("kpas", "kdas"))
    assert hi - lo > 20 * (certified.ranges[0][1] - certified.ranges[0][0])
    assert fr.fallback[1] and fr.ranges[1] == auto_range(affine_gains(model, point), "kdas")
    wide = gain_section(model, point, ranges=fr)
    assert wide.stable.mean() >= 0.25 and not wide.stable.all()


def _study_bounds(path) -> dict[str, tuple[float, float]]:
    """The ``[control]`` gain bounds of a scalar-PD study, read from its TOML (defaults 0)."""
    import tomllib

    with open(path, "rb") as fh:
        c = tomllib.load(fh)["control"]
    return {
        "kps": (c.get("kp_min", 0.0), c["kp_max"]),
        "kpas": (-c["kpas_max"], c["kpas_max"]),
        "kds": (c.get("kd_min", 0.0), c["kd_max"]),
        "kdas": (-c["kdas_max"], c["kdas_max"]),
    }


@pytest.mark.slow
def test_stable_frames_of_the_demo_study_stay_within_a_tenth_beyond_its_gain_bounds(demo):
    from pathlib import Path

    model, point = demo
    study = Path(__file__).resolve().parents[1] / "studies" / "whole_arm_ellipse.toml"
    bounds = _study_bounds(study)
    assert bounds["kpas"] == (-1e4, 1e4) and bounds["kds"] == (0.0, 100.0)
    for axes in (("kpas", "kdas"), ("kps", "kds")):
        b = [bounds[a] for a in axes]
        for which in ("stable", "certified"):
            fr = framed_ranges(model, point, axes, which=which, search=b, bounds=b)
            for (lo, hi), (b_lo, b_hi), a in zip(fr.ranges, b, axes, strict=True):
                room = 0.1 * (b_hi - b_lo)
                assert b_lo - room - 1e-9 <= lo < hi <= b_hi + room + 1e-9, (axes, which, a)
    # the exactly stable kpas interval runs past ±1e4 (the test above): its frame stops
    # 10 % past the bounds instead of at auto_range's ±1.4e4
    fr = framed_ranges(model, point, ("kpas", "kdas"), which="stable",
                       search=[bounds["kpas"], bounds["kdas"]],
                       bounds=[bounds["kpas"], bounds["kdas"]])  # fmt: skip
    np.testing.assert_allclose(fr.ranges, [(-1.2e4, 1.2e4), (-120.0, 120.0)], rtol=1e-12)


# ---------------------------------------------------------------------------
# ranges, units, serialisation, bad input
# ---------------------------------------------------------------------------


def test_automatic_ranges_follow_the_documented_rule():
    aff = _toy(gains=(10.0, 3.0, 1.0, 0.0))
    assert auto_range(aff, "kpas") == (-23.0, 23.0)  # both signs: |3| + 2·max(3, kps = 10)
    assert auto_range(aff, "kps") == (0.0, 30.0)  # 10 ± 2·10, cut at 0
    assert auto_range(aff, "kdas") == (-2.0, 2.0)  # scale from kds = 1
    assert auto_range(aff, "kds") == (0.0, 21.0)  # other d-gain is 0: scale from all gains
    zero = _toy(gains=(0.0, 0.0, 0.0, 0.0))
    assert auto_range(zero, "kps", span=3.0) == (0.0, 3.0)
    values = gain_section(aff, None, axes=("kpas", "kps"), resolution=(11, 5), frame="auto").values
    np.testing.assert_array_equal(values[0], -values[0][::-1])
    assert values[0][5] == 0.0 and values[1][0] == 0.0 and values[1][-1] == 30.0


def test_gain_units_follow_the_joint_kinds():
    assert gain_units(MODELS["whole_arm_2r"]) == ("N*m/rad",) * 2 + ("N*m*s/rad",) * 2
    assert gain_units(MODELS["parallel_jaw"]) == ("N/m",) * 2 + ("N*s/m",) * 2
    diagonal = GraspModel(gripper_topologies.load("whole_arm_2r"), RUBBER, "diagonal")
    assert gain_units(diagonal) == ("N*m/rad",) * 2 + ("N*m*s/rad",) * 2


def test_to_dataset_names_every_array_with_units_and_axes():
    gmap = gain_section(_toy(gains=(1.0, 0.0, 1.0, 0.0)), None, resolution=(5, 7))
    bundle = gmap.to_dataset()
    kpas = bundle.coords["kpas"]
    assert kpas.dims == ("kpas",) and kpas.attrs["units"] == "N*m/rad"
    np.testing.assert_array_equal(kpas.values, gmap.values[0])
    assert list(bundle.data_vars) == ["margin", "certified", "decay_rate", "alpha", "beta",
                                      "gamma", "delta"]  # fmt: skip
    margin = bundle["margin"]
    assert margin.dims == ("kpas", "kdas") and margin.shape == (5, 7)
    np.testing.assert_array_equal(margin.values, gmap.margin)
    assert margin.attrs["units"] == "1" and bundle["certified"].dtype == bool
    assert bundle["decay_rate"].attrs["units"] == "1/s"
    assert bundle["alpha"].attrs["units"] == "1/s^2"
    assert bundle.attrs["axes"] == ["kpas", "kdas"]
    assert "robustness_kpas_certified_up" in bundle.attrs
    # the layout stored before framing existed is all still there; framing only adds
    # (and the sound verdict its count of indeterminate points)
    assert bundle.attrs["indeterminate_points"] == 0
    old = {"axes", "gain_names", "gain_units", "gains", "sigma_tol", "label",
           "indeterminate_points"} | {
        f"robustness_{g}_{r}_{k}"
        for g in ("kpas", "kdas")
        for r in ("certified", "stable")
        for k in ("inside", "down", "up", "down_relative", "up_relative")
    } | {"robustness_kpas_extent", "robustness_kdas_extent"}  # fmt: skip
    assert old <= set(bundle.attrs)
    added = set(bundle.attrs) - old
    assert added == {"frame_region", "frame_which", "frame_fill", "frame_margin"} | {
        f"range_{k}_{g}"
        for k in ("source", "fallback", "crop", "clipped")
        for g in ("kpas", "kdas")
    }
    assert bundle.attrs["range_source_kpas"] == gmap.range_sources[0]
    assert bundle.attrs["frame_region"] == "certified"
    explicit = gain_section(_toy(), None, ranges=((-1.0, 1.0), (-2.0, 2.0)), resolution=5)
    attrs = explicit.to_dataset().attrs
    assert set(attrs) - old == {"range_source_kpas", "range_source_kdas"}
    assert attrs["range_source_kdas"] == "explicit"


def test_bad_map_input_raises_value_errors_naming_the_problem():
    model = MODELS["whole_arm_2r"]
    point = _design(model, 0)
    with pytest.raises(ValueError, match="bogus"):
        gain_section(model, point, axes=("kps", "bogus"))
    with pytest.raises(ValueError, match="distinct"):
        gain_section(model, point, axes=("kps", "kps"))
    with pytest.raises(ValueError, match="lo < hi"):
        gain_section(model, point, ranges=((5.0, 1.0), None))
    with pytest.raises(ValueError, match="resolution"):
        gain_section(model, point, resolution=1)
    with pytest.raises(ValueError, match="point"):
        gain_section(model, None)
    with pytest.raises(ValueError, match="span"):
        gain_section(model, point, span=-1.0)
    with pytest.raises(ValueError, match="exceed"):
        gain_grid(model, point, resolution=100)
    fixture = GraspModel(gripper_topologies.load("fixture", k=2, pad_radius=0.01), RUBBER)
    with pytest.raises(ValueError, match="no joints"):
        gain_section(fixture, replace(point, gains=np.zeros(0)))
    with pytest.raises(ValueError, match="D must"):
        AffineGains(D=np.ones(3), Kp0=np.eye(3), Kd0=np.eye(3), Kp_basis=np.zeros((0, 3, 3)),
                    Kd_basis=np.zeros((0, 3, 3)), gain_names=(), gains=np.zeros(0))  # fmt: skip


# ---------------------------------------------------------------------------
# grasp regions on a closed boundary
# ---------------------------------------------------------------------------


def test_stable_arcs_join_runs_across_s_equal_one():
    s = np.arange(8) / 8
    mask = np.array([1, 1, 0, 0, 1, 0, 1, 1], dtype=bool)
    wrap, single = stable_arcs(s, mask)
    assert wrap.indices == (6, 7, 0, 1)
    assert (wrap.start, wrap.end, wrap.lower, wrap.upper) == (0.75, 0.125, 0.6875, 0.1875)
    assert wrap.extent == 0.5 and wrap.midpoint == 0.9375 and not wrap.full
    assert single.indices == (4,) and single.start == single.end == 0.5
    assert (single.lower, single.upper, single.extent) == (0.4375, 0.5625, 0.125)
    assert wrap.contains(0.0) and wrap.contains(0.95) and not wrap.contains(0.3)
    (full,) = stable_arcs(s, np.ones(8, dtype=bool))
    assert full.full and full.extent == 1.0 and full.indices == tuple(range(8))
    assert stable_arcs(s, np.zeros(8, dtype=bool)) == ()


def test_stable_arc_extent_uses_the_cells_of_non_uniform_samples():
    (arc,) = stable_arcs([0.0, 0.1, 0.5, 0.6], np.array([False, True, True, False]))
    assert arc.indices == (1, 2)
    np.testing.assert_allclose([arc.lower, arc.upper, arc.extent], [0.05, 0.55, 0.5])
    (arc,) = stable_arcs([0.0, 0.1, 0.5, 0.9], np.array([True, False, False, True]))
    np.testing.assert_allclose([arc.lower, arc.upper, arc.extent], [0.7, 0.05, 0.35])


def test_stable_arcs_partition_the_feasible_samples_of_random_masks():
    rng = np.random.default_rng(4)
    n = 17
    for _ in range(60):
        mask = rng.random(n) < 0.6
        arcs = stable_arcs(np.arange(n) / n, mask)
        covered = [i for a in arcs for i in a.indices]
        assert sorted(covered) == list(np.flatnonzero(mask))  # disjoint and complete
        for a in arcs:
            steps = np.diff(a.indices) % n
            assert np.all(steps == 1)  # consecutive modulo n
            if not a.full:  # maximal: both neighbours are infeasible
                assert not mask[(a.indices[0] - 1) % n] and not mask[(a.indices[-1] + 1) % n]
        np.testing.assert_allclose(sum(a.extent for a in arcs), mask.mean())


def test_stable_arcs_reject_unsorted_positions_and_non_boolean_masks():
    with pytest.raises(ValueError, match="increasing"):
        stable_arcs([0.0, 0.5, 0.2], np.ones(3, dtype=bool))
    with pytest.raises(ValueError, match="boolean"):
        stable_arcs([0.0, 0.5], [1, 0])
    with pytest.raises(ValueError, match="boolean"):
        stable_regions(np.ones(5, dtype=bool))


def _torus_components(mask, periodic, diagonal=False):
    """Brute-force flood fill: the partition of True cells into connected sets."""
    n1, n2 = mask.shape
    steps = [(1, 0), (-1, 0), (0, 1), (0, -1)]
    if diagonal:
        steps += [(1, 1), (1, -1), (-1, 1), (-1, -1)]
    seen, parts = set(), set()
    for start in map(tuple, np.argwhere(mask)):
        if start in seen:
            continue
        part, queue = set(), deque([start])
        seen.add(start)
        while queue:
            i, j = queue.popleft()
            part.add((i, j))
            for di, dj in steps:
                a, b = i + di, j + dj
                if periodic[0]:
                    a %= n1
                if periodic[1]:
                    b %= n2
                if 0 <= a < n1 and 0 <= b < n2 and mask[a, b] and (a, b) not in seen:
                    seen.add((a, b))
                    queue.append((a, b))
        parts.add(frozenset(part))
    return parts


def test_stable_regions_merge_components_across_both_periodic_edges():
    mask = np.zeros((6, 8), dtype=bool)
    mask[0, 2:4] = mask[5, 3] = True  # joined across axis 0
    mask[2:4, 0] = mask[2:4, 7] = True  # joined across axis 1
    mask[2, 4] = True  # alone
    result = stable_regions(mask)
    assert [r.size for r in result.regions] == [4, 3, 1]
    assert {tuple(map(tuple, r.cells)) for r in result.regions} == {
        ((2, 0), (2, 7), (3, 0), (3, 7)),
        ((0, 2), (0, 3), (5, 3)),
        ((2, 4),),
    }
    np.testing.assert_array_equal(result.labels > 0, mask)
    assert len(stable_regions(mask, periodic=(False, False)).regions) == 5
    corner = np.zeros((5, 5), dtype=bool)
    corner[0, 0] = corner[4, 4] = True
    assert len(stable_regions(corner).regions) == 2
    assert len(stable_regions(corner, connectivity=2).regions) == 1  # diagonal through the corner


@pytest.mark.parametrize("periodic", [(True, True), (True, False), (False, True)])
@pytest.mark.parametrize("connectivity", [1, 2])
def test_stable_regions_equal_a_brute_force_flood_fill(periodic, connectivity):
    rng = np.random.default_rng(11)
    for _ in range(10):
        mask = rng.random((9, 7)) < 0.45
        result = stable_regions(mask, periodic=periodic, connectivity=connectivity)
        got = {frozenset(map(tuple, r.cells)) for r in result.regions}
        assert got == _torus_components(mask, periodic, diagonal=connectivity == 2)
        for r in result.regions:
            assert np.all(result.labels[tuple(r.cells.T)] == r.label)
            assert r.fraction == r.size / mask.size


def test_region_interior_cell_is_the_deepest_cell_even_across_the_wrap():
    mask = np.zeros((9, 9), dtype=bool)
    mask[np.ix_([7, 8, 0, 1, 2], range(2, 7))] = True  # a 5×5 block through row 0
    (region,) = stable_regions(mask).regions
    assert region.interior_cell == (0, 4) and region.interior_depth == 3.0
    (whole,) = stable_regions(np.ones((3, 4), dtype=bool)).regions
    assert whole.size == 12 and whole.interior_depth == np.inf
