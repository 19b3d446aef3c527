"""The whole-arm paper's findings on the whole-arm grasp of the ellipse, as tests
(docs/theory/codesign.rst).

The grasp: the whole-arm paper's 120 × 80 mm ellipse at d* = (20, 170) mm, θ0* = 0, held under
gravity by the 2R whole-arm finger (30 mm pads, rubber-like Hertz–Walton contact,
scalar PD controller), designed by the co-design NLP in criterion mode (ω0 = 900
rad/s) inside one dimension cell: the base at the origin (as in
``studies/whole_arm_ellipse.toml``), both links 0.45–0.8 m and the pads at most
0.45 m along them, so each pad sits on its link (the session fixture
``whole_arm_design`` of ``tests/conftest.py``).

Every claim is established on the **independent reference** of
``tests/reference.py`` (numpy, from the theory pages: its own kinematics, contact frames,
Hertz–Walton forces, balance, criterion and eigenvalues) — never on the model's
own outputs — and then the project's answer (``GraspModel.linearize``,
``codesign.stability.criterion``, the maps of ``codesign.maps``) is required to
agree with the reference's. Tolerances come from the methods: both
linearisations are exact to rounding (~1e-14 relative, so margins agree to
~1e-8), minimisers stop at ``xatol``, grids at their step.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from conftest import WHOLE_ARM_CELL_HI, WHOLE_ARM_CELL_LO
from problems import whole_arm_ellipse
from reference import Reference, criterion, decay_rate, rel_error
from scipy.optimize import brentq, minimize_scalar

from codesign.maps import gain_section, robustness
from codesign.stability import criterion as project_criterion

GAIN_LO, GAIN_HI = [0, -1e4, 0, -100], [1e4, 1e4, 100, 100]
CELL_LO, CELL_HI = WHOLE_ARM_CELL_LO, WHOLE_ARM_CELL_HI  # imported by tests/test_app_figures.py
KPS, KPAS, KDS, KDAS = range(4)
MARGIN_TOL = 1e-7  # two exact linearisations (1e-14 relative) → margins agree to ~1e-8
XATOL = 1e-7  # [N·m/rad] the minimisers' stopping tolerance


def _whole_arm():
    """The whole-arm paper's ellipse in the 2R whole-arm finger (factory in tests/problems.py)."""
    return whole_arm_ellipse()


class Ref:
    """The reference's linearisation of a grasp with zero gains; gains added as the theory says."""

    def __init__(self, ref, point):
        self.ref, self.point = ref, point
        self.base = ref.linearize(replace(point, gains=np.zeros(4), tau_star=None))

    def system(self, gains):
        kp, kd = self.ref.controller(np.asarray(gains, dtype=float))
        Kp, Kd = self.base.Kp.copy(), self.base.Kd.copy()
        Kp[3:, 3:] += kp
        Kd[3:, 3:] += kd
        return self.base.D, Kp, Kd

    def margin(self, gains):
        return criterion(*self.system(gains)).margin

    def sigma(self, gains):
        return decay_rate(*self.system(gains))

    def with_slopes(self, slopes):
        """The same grasp with other loading slopes (Kp does not depend on the wrench or τ*)."""
        return Ref(self.ref, replace(self.point, slopes=np.asarray(slopes, dtype=float)))

    def tangential_forces(self):
        return self.ref.contact_forces(self.point.q, self.point)[:, 1]


@pytest.fixture(scope="module")
def grasp(whole_arm_design):
    model, _problem, _comb, result = whole_arm_design
    return model, result, Ref(Reference(model.topology, model.contact_law), result.point)


@pytest.fixture(scope="module")
def low_stiffness_section(grasp):
    """(kps, kpas) section at low kps: kps ∈ [1, 20] step 0.1, kpas ∈ [−40, 40] step 0.5."""
    model, result, _ = grasp
    return gain_section(model, result.point, ("kps", "kpas"), ranges=[(1.0, 20.0), (-40.0, 40.0)],
                        resolution=(191, 161))  # fmt: skip


def _with_gain(gains, j, value):
    g = np.array(gains, dtype=float)
    g[j] = value
    return g


def _model_system(model, point, gains):
    lin = model.linearize(replace(point, gains=np.asarray(gains, dtype=float)))
    return lin.D, lin.Kp, lin.Kd


def _kpas_optimum(system, gains):
    """The kpas minimising γ at kdas = 0 (where δ = 0 and the margin is 1 − γ²/(αβ²)).

    γ(kpas) = ‖skew(D^-1/2 (Kp0 + kpas E) D^-1/2)‖₂ is the norm of an affine function:
    convex, so the bounded scalar minimiser finds the optimum to ``XATOL``.
    """
    base = _with_gain(gains, KDAS, 0.0)

    def gamma(k):
        return criterion(*system(_with_gain(base, KPAS, k))).gamma

    return minimize_scalar(gamma, bounds=(-300.0, 300.0), method="bounded",
                           options={"xatol": XATOL}).x  # fmt: skip


def _assert_maps_agree(gm, reference_margin):
    """The maps' margins equal the reference's (both −inf where α or β ≤ 0)."""
    finite = np.isfinite(reference_margin)
    np.testing.assert_array_equal(np.isfinite(gm.margin), finite)
    np.testing.assert_allclose(gm.margin[finite], reference_margin[finite], rtol=MARGIN_TOL,
                               atol=MARGIN_TOL)  # fmt: skip
    clear = ~finite | (np.abs(reference_margin) > MARGIN_TOL)
    np.testing.assert_array_equal(gm.certified[clear], (reference_margin > 0)[clear])


# ---------------------------------------------------------------------------
# (0) the grasp itself
# ---------------------------------------------------------------------------


def test_designed_grasp_is_an_equilibrium_inside_the_friction_cones_by_the_reference(grasp):
    """Object and chain balance to 1e-8 of the largest contact force, |f_t| ≤ μ f_n, and the
    model's D, Kp, Kd equal the reference's to 1e-8."""
    model, _result, r = grasp
    p = r.point
    forces = r.ref.contact_forces(p.q, p)
    assert all(c["dn"] > 0 for c in r.ref.contacts(p.q, p.dims, p.geometry))
    assert np.all(np.abs(forces[:, 1]) <= model.contact_law.mu * forces[:, 0])
    full = r.ref.linearize(p)
    np.testing.assert_allclose(full.residual, 0.0, atol=1e-8 * forces.max())
    lin = model.linearize(p)
    for name in ("D", "Kp", "Kd"):
        assert rel_error(getattr(lin, name), getattr(full, name)) < 1e-8, name


# ---------------------------------------------------------------------------
# (1) symmetry in kdas, shift along kpas
# ---------------------------------------------------------------------------


def test_criterion_region_in_kpas_kdas_is_mirror_symmetric_in_kdas(grasp):
    """On the reference: m(kpas, kdas) = m(kpas, −kdas), because Kd's skew part is the
    controller's alone (δ = |kdas|·‖D^-1/2 S D^-1/2‖, β and γ do not depend on kdas);
    the margin does vary with kdas, and the region is *not* symmetric in kpas.
    The project's map of the section equals the reference's margin point by point.
    """
    model, result, r = grasp
    point = result.point
    gm = gain_section(model, point, ("kpas", "kdas"), ranges=[(-300.0, 300.0), (-80.0, 80.0)],
                      resolution=(61, 41))  # fmt: skip
    kpas, kdas = gm.values
    np.testing.assert_allclose(kdas, -kdas[::-1], atol=1e-12)
    m = np.array([[r.margin(_with_gain(_with_gain(point.gains, KPAS, a), KDAS, b)) for b in kdas]
                  for a in kpas])  # fmt: skip
    finite = np.isfinite(m)
    assert (m > 0).any() and not (m > 0).all()
    np.testing.assert_array_equal(finite, finite[:, ::-1])
    np.testing.assert_allclose(m[finite], m[:, ::-1][finite], rtol=1e-12, atol=1e-12)
    assert np.max(np.ptp(np.where(finite, m, 0.0), axis=1)) > 0.5  # varies with kdas
    both = finite & finite[::-1]
    assert np.max(np.abs(m - m[::-1])[both]) > 1e-2  # no mirror symmetry in kpas
    _assert_maps_agree(gm, m)


def test_criterion_region_is_shifted_along_kpas_when_the_contacts_carry_tangential_force(grasp):
    """The margin's best kpas (at kdas = 0) is not 0 when the contacts carry f_t, and is 0
    without tangential force (slopes 0: the contacts' part of Kp is symmetric and
    kpas·S only adds skew). Reference optimum; the model's optimum and the maps'
    best grid point must agree with it.
    """
    model, result, r = grasp
    point = result.point
    assert np.all(np.abs(r.tangential_forces()) > 1e-3)  # the design's contacts carry f_t [N]
    best = _kpas_optimum(r.system, point.gains)
    assert abs(best) > 0.5, best  # [N·m/rad]: well off the origin
    model_best = _kpas_optimum(lambda g: _model_system(model, point, g), point.gains)
    assert abs(model_best - best) <= 10 * XATOL
    gm = gain_section(model, replace(point, gains=_with_gain(point.gains, KDAS, 0.0)),
                      ("kpas", "kdas"), ranges=[(-300.0, 300.0), (-1.0, 1.0)],
                      resolution=(1201, 3))  # fmt: skip
    values = gm.values[0]
    assert gm.values[1][1] == 0.0
    assert abs(values[np.argmax(gm.margin[:, 1])] - best) <= values[1] - values[0]

    control = r.with_slopes(np.zeros(2))
    np.testing.assert_allclose(control.tangential_forces(), 0.0, atol=1e-12)  # rounding [N]
    assert abs(_kpas_optimum(control.system, point.gains)) <= 10 * XATOL


def test_equal_tangential_forces_shift_the_region_and_opposite_signs_shift_it_the_other_way(
    grasp,
):
    """Loading slopes chosen (by the reference's law) for f_t = (f, f), (f, −f) and their
    negatives, f = 0.1 N, at the design's overlaps:

    - equal forces shift the optimum off 0 (not only unequal ones, as the whole-arm paper has it);
    - forces of opposite signs shift it the other way than equal forces;
    - reversing every tangential force reverses the shift exactly: the skew part is
      linear and homogeneous in (c, kpas), and γ is a norm.

    The model's optimum agrees with the reference's in every case.
    """
    model, result, r = grasp
    point = result.point
    unit = r.with_slopes(np.ones(2)).tangential_forces()  # f_t per unit slope [N]
    f = 0.1
    shift = {}
    for name, forces in {"equal": (f, f), "opposite": (f, -f), "-equal": (-f, -f),
                         "-opposite": (-f, f)}.items():  # fmt: skip
        loaded = r.with_slopes(np.array(forces) / unit)
        np.testing.assert_allclose(loaded.tangential_forces(), forces, rtol=1e-12)
        shift[name] = _kpas_optimum(loaded.system, point.gains)
        model_point = replace(point, slopes=loaded.point.slopes)
        model_shift = _kpas_optimum(lambda g, p=model_point: _model_system(model, p, g),
                                    point.gains)  # fmt: skip
        assert abs(model_shift - shift[name]) <= 10 * XATOL, (name, model_shift, shift[name])
    assert abs(shift["equal"]) > 1.0, shift
    assert np.sign(shift["opposite"]) == -np.sign(shift["equal"]), shift
    assert abs(shift["-equal"] + shift["equal"]) <= 10 * XATOL, shift
    assert abs(shift["-opposite"] + shift["opposite"]) <= 10 * XATOL, shift


# ---------------------------------------------------------------------------
# (2) sensitivity to the anti-symmetric gains
# ---------------------------------------------------------------------------


def _edge(r, gains, j, value, distance, direction):
    """The certified edge along gain j found by brentq on the reference margin."""
    edge = value + direction * distance

    def f(x):
        return max(r.margin(_with_gain(gains, j, x)), -1.0)  # -inf (α or β ≤ 0) is outside

    width = max(0.02 * distance, 1e-6)
    return brentq(f, edge - width, edge + width, xtol=1e-9 * max(1.0, abs(edge)))


def test_certified_edges_are_far_nearer_along_the_antisymmetric_gains_in_gain_units(grasp):
    """Stability is more sensitive to kpas and kdas — in absolute terms, on the common
    scale of each controller matrix.

    ``maps.robustness`` distances from the design to the certified edges must be the
    reference margin's zeros (brentq) within the sweep's step. On the scale
    ``‖K_c‖`` of the matrix each gain belongs to (``√(kps² + kpas²)`` or
    ``√(kds² + kdas²)``) the edge along kpas is more than 20× nearer than along kps,
    and along kdas nearer than along kds; kps and kds can grow without limit.
    (Relative to each gain's *own* design value the ranking reverses — the NLP
    leaves the anti-symmetric gains near 0, so that measure divides by an arbitrary
    small number and is not used.)
    """
    model, result, r = grasp
    point = result.point
    rob = {g: robustness(model, point, g) for g in ("kps", "kpas", "kds", "kdas")}
    for j, g in enumerate(("kps", "kpas", "kds", "kdas")):
        e = rob[g].certified
        assert e.inside
        for distance, direction in ((e.down, -1.0), (e.up, 1.0)):
            if np.isfinite(distance):
                step = (rob[g].extent[1] - rob[g].extent[0]) / (rob[g].resolution - 1)
                exact = _edge(r, point.gains, j, rob[g].value, distance, direction)
                assert abs(exact - (rob[g].value + direction * distance)) <= step
    assert np.isinf(rob["kps"].certified.up) and np.isinf(rob["kds"].certified.up)
    for j in (KPS, KDS):  # the reference agrees: certified far beyond the sweep
        assert r.margin(_with_gain(point.gains, j, 100 * point.gains[j])) > 0
    kp_norm = np.hypot(point.gains[KPS], point.gains[KPAS])
    kd_norm = np.hypot(point.gains[KDS], point.gains[KDAS])
    common = {
        g: rob[g].certified.smallest / (kp_norm if g.startswith("kp") else kd_norm) for g in rob
    }
    assert common["kpas"] < common["kps"] / 20, common
    assert common["kdas"] < common["kds"], common


# ---------------------------------------------------------------------------
# (3) an anti-symmetric gain certifies, and stabilises
# ---------------------------------------------------------------------------


def _best_kpas_margin(r, gains):
    """max over kpas ∈ [−40, 40] of the reference margin (bounded scalar search)."""
    res = minimize_scalar(lambda k: -max(r.margin(_with_gain(gains, KPAS, k)), -10.0),
                          bounds=(-40.0, 40.0), method="bounded",
                          options={"xatol": 1e-6})  # fmt: skip
    return res.x, -res.fun


def test_an_antisymmetric_gain_certifies_a_grasp_that_kpas_zero_leaves_uncertified(
    grasp, low_stiffness_section
):
    """The whole-arm paper: increasing the anti-symmetric part can be what makes the grasp stable.

    On the reference, over kps ∈ [1, 20] N·m/rad (kds, kdas at the design), some kps
    leave kpas = 0 uncertified (m ≤ 0) while a kpas ≠ 0 certifies them (m > 0), and
    there the reference's eigenvalues decay. The project's criterion and its
    (kps, kpas) map say the same at those gains.
    """
    model, result, r = grasp
    point = result.point
    found = []
    for kps in np.arange(1.0, 20.0, 0.25):
        g = _with_gain(point.gains, KPS, kps)
        m0 = r.margin(_with_gain(g, KPAS, 0.0))
        k_best, m_best = _best_kpas_margin(r, g)
        if m0 <= -MARGIN_TOL and m_best > MARGIN_TOL:
            found.append((kps, k_best, m0, m_best))
    assert found, "no grasp certified only by an anti-symmetric gain"
    for kps, k_best, m0, m_best in found:
        g = _with_gain(point.gains, KPS, kps)
        assert abs(k_best) > 0.5
        assert r.sigma(_with_gain(g, KPAS, k_best)) > 0
        for k, m in ((0.0, m0), (k_best, m_best)):
            got = project_criterion(*_model_system(model, point, _with_gain(g, KPAS, k)))
            np.testing.assert_allclose(got.margin, m, rtol=MARGIN_TOL, atol=MARGIN_TOL)
            assert bool(got.certified) == (m > 0)
    gm = low_stiffness_section
    kps_axis, kpas_axis = gm.values
    sample = [(i, j) for i in range(0, kps_axis.size, 19) for j in range(0, kpas_axis.size, 16)]
    for i, j in sample:
        g = _with_gain(_with_gain(point.gains, KPS, kps_axis[i]), KPAS, kpas_axis[j])
        m = r.margin(g)
        if np.isfinite(m):
            np.testing.assert_allclose(gm.margin[i, j], m, rtol=MARGIN_TOL, atol=MARGIN_TOL)
        else:
            assert gm.margin[i, j] == -np.inf


def test_an_antisymmetric_gain_stabilises_a_grasp_that_is_unstable_at_kpas_zero(grasp):
    """By the reference's eigenvalues: at some low kps the grasp is unstable with kpas = 0
    (σ < 0) and stable with some |kpas| ≤ 60 N·m/rad (σ > 0) while Kp's symmetric part is
    indefinite (α < 0: the criterion cannot see it, only the exact analysis can).
    The model's decay rates there equal the reference's.
    """
    model, result, r = grasp
    point = result.point
    kpas_grid = np.linspace(-60.0, 60.0, 25)
    cases = []
    for kps in np.arange(0.5, 6.0, 0.5):
        g = _with_gain(point.gains, KPS, kps)
        if r.sigma(_with_gain(g, KPAS, 0.0)) >= 0:
            continue
        rescued = [k for k in kpas_grid if r.sigma(_with_gain(g, KPAS, k)) > 0]
        if rescued:
            cases.append((g, rescued[0]))
    assert cases, "no unstable grasp that an anti-symmetric gain stabilises"
    for g, k in cases:
        for gains in (_with_gain(g, KPAS, 0.0), _with_gain(g, KPAS, k)):
            system = r.system(gains)
            lam = np.abs(np.linalg.eigvals(
                np.block([[np.zeros((5, 5)), np.eye(5)],
                          [-np.linalg.solve(system[0], system[1]),
                           -np.linalg.solve(system[0], system[2])]]))).max()  # fmt: skip
            got = model.linearize(replace(point, gains=gains)).decay_rate
            np.testing.assert_allclose(got, decay_rate(*system), atol=1e-9 * lam)
        assert criterion(*r.system(_with_gain(g, KPAS, 0.0))).alpha < 0


# ---------------------------------------------------------------------------
# (4) the criterion is never optimistic
# ---------------------------------------------------------------------------


@pytest.mark.slow
def test_every_certified_grid_point_is_exactly_stable(grasp, low_stiffness_section):
    """σ > 0 wherever m > 0 on four sections, and the project's maps agree with the reference.

    The sections: (kpas, kdas) ∈ ±300 × ±80 and (kds, kdas) ∈ [0, 120] × ±80
    through the design, (kps, kds) over the automatic ranges, and the low-stiffness
    (kps, kpas) section. On each, the five certified points of least margin (the
    nearest to the criterion's edge) are re-checked on the reference: certified
    with the same margin, and decaying eigenvalues. The exactly stable region is
    larger than the certified one (the criterion is sufficient, not necessary).
    """
    model, result, r = grasp
    point = result.point
    sections = [
        gain_section(model, point, ("kpas", "kdas"), ranges=[(-300.0, 300.0), (-80.0, 80.0)],
                     resolution=(121, 81)),
        gain_section(model, point, ("kds", "kdas"), ranges=[(0.0, 120.0), (-80.0, 80.0)],
                     resolution=(61, 81)),
        gain_section(model, point, ("kps", "kds"), resolution=101),
        low_stiffness_section,
    ]  # fmt: skip
    for gm in sections:
        assert gm.certified.any() and not gm.certified.all(), gm.axes
        assert np.all(gm.decay_rate[gm.certified] > 0), gm.axes
        assert gm.stable.sum() >= gm.certified.sum()
        idx = np.argwhere(gm.certified)
        nearest = idx[np.argsort(gm.margin[gm.certified])[:5]]
        for i, j in nearest:
            g = np.array(point.gains)
            g[list(gm.gain_names).index(gm.axes[0])] = gm.values[0][i]
            g[list(gm.gain_names).index(gm.axes[1])] = gm.values[1][j]
            np.testing.assert_allclose(gm.margin[i, j], r.margin(g), rtol=MARGIN_TOL,
                                       atol=MARGIN_TOL)  # fmt: skip
            assert r.margin(g) > 0 and r.sigma(g) > 0
    low = low_stiffness_section
    assert low.stable.sum() > low.certified.sum()
