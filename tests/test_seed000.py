"""Seed 000's findings on the whole-arm grasp of the ellipse, as tests (MODEL.md §9).

The grasp: seed 000's 120 × 80 mm ellipse at d* = (20, 170) mm, θ0* = 0, held under
gravity by the 2R whole-arm finger (30 mm pads, rubber-like Hertz–Walton contact,
scalar PD controller), designed by the co-design NLP in criterion mode (ω0 = 900
rad/s) as in ``tests/test_nlp.py``, inside one dimension cell: the base at the
origin (as in ``studies/whole_arm_ellipse.toml``), both links 0.45–0.8 m and the
pads at most 0.45 m along them, so each pad sits on its link. (Without the cell the
NLP returns ``pad2_along = 0.71 m`` on a 0.23 m link 2: the topology's box bounds do
not tie a pad's position to its link's length.) The solve finds q* = (5.6°,
141.4°) — the seed's is (2.6°, 143.3°) — with f_n = (17.7, 1.0) N and
f_t = (−0.52, 0.029) N.

Every claim is checked with quantities computed here from the model's
linearisation (``GraspModel.linearize`` at the gains in question, by automatic
differentiation) with plain numpy/scipy — mass-normalisation by ``sqrtm(D)``,
eigenvalues of the symmetric parts, spectral norms of the skew parts and the
eigenvalues of ``A`` — not with the batched, affine machinery of
:mod:`codesign.maps` that the maps use.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from problems import whole_arm_ellipse
from scipy.linalg import sqrtm
from scipy.optimize import brentq, minimize_scalar

from codesign.maps import gain_section, robustness
from codesign.nlp import NLPOptions, build_nlp

GAIN_LO, GAIN_HI = [0, -1e4, 0, -100], [1e4, 1e4, 100, 100]
# link1_length, link2_length, pad1_along, pad2_along, base_x, base_y [m]
CELL_LO = np.array([0.45, 0.45, 0.0, 0.0, 0.0, 0.0])
CELL_HI = np.array([0.80, 0.80, 0.45, 0.45, 0.0, 0.0])
KPS, KPAS, KDS, KDAS = range(4)


def _whole_arm():
    """Seed 000's ellipse in the 2R whole-arm finger (shared factory in tests/problems.py)."""
    return whole_arm_ellipse()


@pytest.fixture(scope="module")
def grasp():
    model, problem, comb = _whole_arm()
    nlp = build_nlp(problem, NLPOptions(stability="criterion", omega0=900.0))
    result = nlp.solve(comb, CELL_LO, CELL_HI)
    assert result.success, result.message
    return model, result


@pytest.fixture(scope="module")
def low_stiffness_section(grasp):
    """(kps, kpas) section at low kps: kps ∈ [1, 20] step 0.1, kpas ∈ [−40, 40] step 0.5."""
    model, result = grasp
    return gain_section(model, result.point, ("kps", "kpas"), ranges=[(1.0, 20.0), (-40.0, 40.0)],
                        resolution=(191, 161))  # fmt: skip


# ---------------------------------------------------------------------------
# the independent check: criterion and eigenvalues from the linearisation
# ---------------------------------------------------------------------------


def _linearised(model, point, gains):
    lin = model.linearize(replace(point, gains=np.asarray(gains, dtype=float)))
    return lin.D, lin.Kp, lin.Kd


def _criterion(D, Kp, Kd):
    """(α, β, γ, δ, m) of MODEL.md §6 with plain numpy: D^-1/2 by sqrtm, ‖·‖₂ by SVD."""
    W = np.linalg.inv(np.real(sqrtm(D)))
    P, Q = W @ Kp @ W, W @ Kd @ W
    alpha = np.linalg.eigvalsh((P + P.T) / 2).min()
    beta = np.linalg.eigvalsh((Q + Q.T) / 2).min()
    gamma = np.linalg.norm((P - P.T) / 2, 2)
    delta = np.linalg.norm((Q - Q.T) / 2, 2)
    if alpha <= 0 or beta <= 0:
        return alpha, beta, gamma, delta, -np.inf
    return alpha, beta, gamma, delta, 1 - (gamma**2 + beta * gamma * delta) / (alpha * beta**2)


def _sigma(D, Kp, Kd):
    """−max Re λ of A = [[0, I], [−D⁻¹Kp, −D⁻¹Kd]]."""
    n = D.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(D, Kp), -np.linalg.solve(D, Kd)]])  # fmt: skip
    return -np.max(np.linalg.eigvals(A).real)


def _margin(model, point, gains):
    return _criterion(*_linearised(model, point, gains))[4]


def _with_gain(gains, j, value):
    g = np.array(gains, dtype=float)
    g[j] = value
    return g


def _rebalanced(model, point, slopes):
    """The grasp with other loading slopes, in equilibrium again.

    The external wrench takes up the object's new net load and τ* is recomputed;
    neither enters Kp (a constant wrench and a feed-forward torque are constant
    generalised forces).
    """
    p = replace(point, slopes=np.asarray(slopes, dtype=float), tau_star=None)
    p = replace(p, wrench=p.wrench - model.equilibrium(p).object_residual)
    np.testing.assert_allclose(model.linearize(p).residual, 0.0, atol=1e-9)
    return p


def _kpas_optimum(model, point, gains):
    """kpas minimising γ (= maximising m at kdas = 0, where δ = 0), by scipy on the model.

    Kp is affine in kpas; its slope is taken from two linearisations, not assumed.
    """
    D, Kp0, _ = _linearised(model, point, _with_gain(gains, KPAS, 0.0))
    slope = _linearised(model, point, _with_gain(gains, KPAS, 1.0))[1] - Kp0
    W = np.linalg.inv(np.real(sqrtm(D)))

    def gamma(k):
        P = W @ (Kp0 + k * slope) @ W
        return np.linalg.norm((P - P.T) / 2, 2)

    return minimize_scalar(gamma, bounds=(-300.0, 300.0), method="bounded",
                           options={"xatol": 1e-6}).x  # fmt: skip


# ---------------------------------------------------------------------------
# (1) symmetry in kdas, shift along kpas
# ---------------------------------------------------------------------------


def test_criterion_region_in_kpas_kdas_is_mirror_symmetric_in_kdas(grasp):
    """m(kpas, kdas) = m(kpas, −kdas) to 1e-10: Kd's skew part is the controller's alone.

    The region is non-trivial (5.7 % of the frame kpas ∈ ±300 N·m/rad, kdas ∈
    ±80 N·m·s/rad is certified, all of it exactly stable), the margin varies along
    kdas, and the region is *not* symmetric in kpas. Three grid points are
    re-evaluated from the model.
    """
    model, result = grasp
    point = result.point
    gm = gain_section(model, point, ("kpas", "kdas"), ranges=[(-300.0, 300.0), (-80.0, 80.0)],
                      resolution=(121, 81))  # fmt: skip
    kpas, kdas = gm.values
    np.testing.assert_array_equal(kdas, -kdas[::-1])
    assert 0.02 < gm.certified.mean() < 0.5
    finite = np.isfinite(gm.margin)
    assert np.max(np.ptp(np.where(finite, gm.margin, 0.0), axis=1)) > 0.5  # varies with kdas
    np.testing.assert_allclose(gm.margin, gm.margin[:, ::-1], rtol=1e-10, atol=0.0)
    mirror_kpas = gm.margin[::-1, :]
    both = finite & np.isfinite(mirror_kpas)
    assert np.max(np.abs(gm.margin - mirror_kpas)[both]) > 1e-2  # no mirror symmetry in kpas
    for i, j in ((50, 30), (60, 10), (57, 40)):
        g = np.array(point.gains)
        g[KPAS] = kpas[i]
        m_pos = _margin(model, point, _with_gain(g, KDAS, kdas[j]))
        m_neg = _margin(model, point, _with_gain(g, KDAS, -kdas[j]))
        np.testing.assert_allclose([m_pos, m_neg], gm.margin[i, j], rtol=1e-8)


def test_criterion_region_is_shifted_along_kpas_when_the_contacts_carry_tangential_force(grasp):
    """The criterion's best kpas is ≈ −4.0 N·m/rad, not 0, for f_t = (−0.52, 0.029) N.

    At kdas = 0 (δ = 0) the margin is ``1 − γ²/(αβ²)``, largest where the skew
    part γ of the mass-normalised Kp is least; the controller's ``kpas·S`` then
    cancels most of the contacts' skew part. On a 1 N·m/rad grid over ±300 the
    margin peaks at kpas = −4 and the certified interval is [−164.5, 156.4]
    (centre −4.07); scipy's minimiser of γ on the model gives −3.99.
    Control: with both loading slopes 0 (no tangential force; the grasp re-balanced
    by the external wrench) the contact part of Kp is symmetric and the optimum is
    kpas = 0 (to 1e-4 N·m/rad; interval ±160.6).
    """
    model, result = grasp
    point = result.point
    assert abs(result.f_t[0] - result.f_t[1]) > 0.4  # unequal tangential forces [N]
    values = np.linspace(-300.0, 300.0, 601)
    step = values[1] - values[0]
    base = _with_gain(point.gains, KDAS, 0.0)
    gm = gain_section(model, replace(point, gains=base), ("kpas", "kdas"),
                      ranges=[(-300.0, 300.0), (-1.0, 1.0)], resolution=(601, 3))  # fmt: skip
    margin = gm.margin[:, 1]
    assert gm.values[1][1] == 0.0
    best = values[np.argmax(margin)]
    certified = values[gm.certified[:, 1]]
    centre = 0.5 * (certified[0] + certified[-1])
    assert abs(best) > step and abs(centre) > step, (best, centre)
    assert abs(best - _kpas_optimum(model, point, base)) <= step
    np.testing.assert_allclose(best, -4.0, atol=step)

    control = _rebalanced(model, point, [0.0, 0.0])
    np.testing.assert_allclose(model.contacts(control, control.q).f_t, 0.0, atol=1e-12)
    assert abs(_kpas_optimum(model, control, base)) < 1e-4
    gc = gain_section(model, replace(control, gains=base), ("kpas", "kdas"),
                      ranges=[(-300.0, 300.0), (-1.0, 1.0)], resolution=(601, 3))  # fmt: skip
    assert abs(values[np.argmax(gc.margin[:, 1])]) <= step


def test_equal_nonzero_tangential_forces_shift_the_region_too(grasp):
    """Not the *inequality* of the tangential forces shifts the region: their presence does.

    Seed 000 (and MODEL.md §9) attribute the shift along kpas to the two contacts
    carrying unequal tangential forces. In this model, loading slopes chosen so that
    both contacts carry f_t = 0.1 N (c = 0.0081 and 0.144; re-balanced by the
    external wrench) shift the optimum further, to kpas = −15.3 N·m/rad; only zero
    tangential forces (previous test) remove the shift. The contact part of Kp's
    skew part comes from Walton's coupling term ``2c/(3(2−ν))`` and the tangential
    preload, each per contact, and the two contacts' parts do not cancel when the
    forces are equal.
    """
    model, result = grasp
    point = result.point
    unit = model.contacts(replace(point, slopes=np.ones(2)), point.q).f_t  # f_t ∝ c at fixed δn
    equal = _rebalanced(model, point, 0.1 / unit)
    np.testing.assert_allclose(model.contacts(equal, equal.q).f_t, [0.1, 0.1], rtol=1e-9)
    best = _kpas_optimum(model, equal, _with_gain(point.gains, KDAS, 0.0))
    assert best < -10.0, best


# ---------------------------------------------------------------------------
# (2) sensitivity to the anti-symmetric gains
# ---------------------------------------------------------------------------


def _edge(model, point, j, value, distance, direction):
    """The certified edge along gain j found by brentq on the independent margin."""
    edge = value + direction * distance

    def f(x):
        m = _margin(model, point, _with_gain(point.gains, j, x))
        return max(m, -1.0)  # -inf (α or β ≤ 0) counts as outside

    width = max(0.02 * distance, 1e-6)
    return brentq(f, edge - width, edge + width, xtol=1e-9 * max(1.0, abs(edge)))


def test_certified_edges_are_far_nearer_along_the_antisymmetric_gains_in_gain_units(grasp):
    """Stability is more sensitive to kpas and kdas — in absolute terms, not relative to
    their own design values.

    ``maps.robustness`` distances from the design (kps, kpas, kds, kdas) =
    (6005, −13.57, 55.73, −0.107) to the certified edges, checked by brentq on the
    independent margin:

    ====  ===========  ==================  =========================
    gain  nearer edge  relative to |gain|  relative to ‖K_c‖ of kind
    ====  ===========  ==================  =========================
    kps   5996 (down)  0.9986              0.9986
    kpas   147 (down)  10.85               0.0245
    kds   55.2 (down)  0.990               0.990
    kdas  35.0 (down)  327                 0.628
    ====  ===========  ==================  =========================

    (N·m/rad, N·m·s/rad; ``‖K_c‖`` is the spectral norm of the controller matrix
    the gain belongs to, ``√(kps² + kpas²)`` or ``√(kds² + kdas²)``.) On the
    common scale of each matrix — equivalently in gain units — the edge lies 41×
    nearer along kpas than along kps and 1.6× nearer along kdas than along kds;
    the symmetric gains can also grow without limit (no upper edge). Relative to
    each gain's *own* design value the ranking is reversed (kpas 10.9 > kps 0.999),
    because the NLP (objective: contact forces) leaves the anti-symmetric gains
    near 0, so that measure divides by an arbitrary small number; it does not
    support the seed's claim and is not used for it.
    """
    model, result = grasp
    point = result.point
    rob = {g: robustness(model, point, g) for g in ("kps", "kpas", "kds", "kdas")}
    for j, g in enumerate(("kps", "kpas", "kds", "kdas")):
        e = rob[g].certified
        assert e.inside
        for distance, direction in ((e.down, -1.0), (e.up, 1.0)):
            if np.isfinite(distance):
                step = (rob[g].extent[1] - rob[g].extent[0]) / (rob[g].resolution - 1)
                exact = _edge(model, point, j, rob[g].value, distance, direction)
                assert abs(exact - (rob[g].value + direction * distance)) <= step
    assert np.isinf(rob["kps"].certified.up) and np.isinf(rob["kds"].certified.up)
    kp_norm = np.hypot(point.gains[KPS], point.gains[KPAS])
    kd_norm = np.hypot(point.gains[KDS], point.gains[KDAS])
    common = {
        g: rob[g].certified.smallest / (kp_norm if g.startswith("kp") else kd_norm) for g in rob
    }
    own = {g: min(rob[g].certified.down_relative, rob[g].certified.up_relative) for g in rob}
    message = f"relative to ‖K_c‖: {common}; relative to own value: {own}"
    assert common["kpas"] < common["kps"] / 20, message
    assert common["kdas"] < common["kds"], message
    assert own["kpas"] > own["kps"] and own["kdas"] > own["kds"], message


# ---------------------------------------------------------------------------
# (3) an anti-symmetric gain certifies, and stabilises
# ---------------------------------------------------------------------------


def test_an_antisymmetric_gain_certifies_a_grasp_that_kpas_zero_leaves_uncertified(
    grasp, low_stiffness_section
):
    """At kps ∈ [4.7, 5.1] N·m/rad (kds, kdas at the design) kpas = 0 is not certified
    (m = −0.35 … −0.016) but kpas = −4 N·m/rad is (m = 0.014 … 0.26).

    Found by a search over the (kps, kpas) plane through the design (kps step
    0.1, kpas step 0.5); each found grasp is re-checked on the model: at kpas = 0
    the margin is negative, at the best kpas positive with σ > 0. (These grasps are
    exactly stable at kpas = 0 too, σ ≈ 0.02–0.03 1/s: the criterion is
    conservative; the next test shows an exactly unstable one.)
    """
    model, result = grasp
    point = result.point
    gm = low_stiffness_section
    kps, kpas = gm.values
    j0 = int(np.flatnonzero(kpas == 0.0)[0])
    rows = np.flatnonzero(~gm.certified[:, j0] & gm.certified.any(axis=1))
    assert rows.size >= 3, kps[rows]
    assert np.all((kps[rows] > 4.0) & (kps[rows] < 6.0)), kps[rows]
    for i in rows:
        j = int(np.argmax(gm.margin[i]))
        assert abs(kpas[j]) > 0
        g = _with_gain(point.gains, KPS, kps[i])
        assert _margin(model, point, _with_gain(g, KPAS, 0.0)) <= 0
        system = _linearised(model, point, _with_gain(g, KPAS, kpas[j]))
        assert _criterion(*system)[4] > 0 and _sigma(*system) > 0


def test_an_antisymmetric_gain_stabilises_a_grasp_that_is_unstable_at_kpas_zero(grasp):
    """At kps = 2.5 N·m/rad the grasp is exactly unstable with kpas = 0 (σ < 0) and
    exactly stable with |kpas| = 40 N·m/rad (σ > 0), by the eigenvalues of A.

    Seed 000: "for some grasp configurations it is necessary to increase the
    system's anti-symmetric part in order to bring it to stable equilibrium". The
    criterion cannot show it here: Kp's symmetric part is indefinite (α < 0), so
    only the exact analysis (the maps' hatched region) finds these grasps. The
    rates are small: σ = −0.018 1/s at kpas = 0, +0.012 1/s at kpas = ±40.
    """
    model, result = grasp
    g = _with_gain(result.point.gains, KPS, 2.5)
    at_zero = _linearised(model, result.point, _with_gain(g, KPAS, 0.0))
    assert _sigma(*at_zero) < 0
    assert _criterion(*at_zero)[0] < 0
    for k in (-40.0, 40.0):
        system = _linearised(model, result.point, _with_gain(g, KPAS, k))
        assert _sigma(*system) > 0, k
        assert _criterion(*system)[4] == -np.inf


# ---------------------------------------------------------------------------
# (4) the criterion is never optimistic
# ---------------------------------------------------------------------------


def test_every_certified_grid_point_is_exactly_stable(grasp, low_stiffness_section):
    """σ > 0 wherever m > 0, on four sections (55 694 grid points).

    The sections: (kpas, kdas) ∈ ±300 × ±80 and (kds, kdas) ∈ [0, 120] × ±80
    through the design, (kps, kds) over the automatic ranges, and the low-stiffness
    (kps, kpas) section. On each, the five certified points of least margin (the
    nearest to the criterion's edge) are re-checked by the eigenvalues of A from
    the model. The exactly stable region is several times larger than the
    certified one (e.g. 33 % vs 90 % of the low-stiffness section).
    """
    model, result = grasp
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
            system = _linearised(model, point, g)
            assert _criterion(*system)[4] > 0
            assert _sigma(*system) > 0
    low = low_stiffness_section
    assert low.stable.mean() > 2 * low.certified.mean()
