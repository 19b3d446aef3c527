"""Tests of codesign.contact: every formula against an independent reference.

References used: central finite differences, the closed forms of the natural-compliance paper /
docs/theory/contact.rst written out here, classical Hertz (via Young's modulus) and Mindlin's
tangential stiffness integrated numerically along the loading path, eigenvalues,
and the paper's published numbers.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import quad

from codesign.contact import (
    ContactLaw,
    HertzCoulomb,
    HertzWalton,
    LinearSpring,
    aluminium_6063_t5,
    effective_radius,
    effective_radius_from_curvature,
    rubber_like,
)

G_AL = 25.86e9  # [Pa]
NUS = (0.0, 0.25, 0.33, 0.5)


def make_law(kind: str, nu: float, mu: float = 0.3, **kw) -> ContactLaw:
    """One law of each kind; nu is ignored by LinearSpring."""
    if kind == "walton-elastic-rigid":
        return HertzWalton(G=G_AL, nu=nu, mu=mu, **kw)
    if kind == "walton-identical":
        return HertzWalton(G=G_AL, nu=nu, mu=mu, pairing="identical", **kw)
    if kind == "coulomb-elastic-rigid":
        return HertzCoulomb(G=G_AL, nu=nu, mu=mu, k_stick=3.0e7, **kw)
    if kind == "coulomb-identical":
        return HertzCoulomb(G=G_AL, nu=nu, mu=mu, k_stick=3.0e7, pairing="identical", **kw)
    if kind == "linear":
        return LinearSpring(k_n=2.0e7, k_t=1.5e7, mu=mu, **kw)
    raise KeyError(kind)


KINDS = (
    "walton-elastic-rigid",
    "walton-identical",
    "coulomb-elastic-rigid",
    "coulomb-identical",
    "linear",
)


# ---------------------------------------------------------------------------
# stiffness
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("nu", NUS)
@pytest.mark.parametrize("kind", KINDS)
def test_stiffness_matches_central_finite_differences(kind, nu):
    law = make_law(kind, nu)
    R = 0.012
    dn, c = np.meshgrid(np.logspace(-7, -3, 9), np.linspace(-1.5, 1.5, 7), indexing="ij")
    dt = c * dn
    h = 1e-4 * dn  # relative step: truncation ~1e-9, round-off ~1e-12

    def ft(a, b):
        return law.tangential_force(R, b, a)

    def fn(a, b):
        return law.normal_force(R, b) + 0.0 * a

    fd = np.empty((*dn.shape, 2, 2))
    for row, f in enumerate((ft, fn)):
        fd[..., row, 0] = (f(dt + h, dn) - f(dt - h, dn)) / (2 * h)
        fd[..., row, 1] = (f(dt, dn + h) - f(dt, dn - h)) / (2 * h)
    K = law.stiffness(R, dn, c)
    assert K.shape == (*dn.shape, 2, 2)
    # entrywise relative error ≤ 1e-6; exact zeros (∂f_n/∂δt, ∂f_t/∂δn at c = 0) to
    # 1e-9 of the largest entry at that point
    scale = np.abs(K).max(axis=(-2, -1), keepdims=True)
    np.testing.assert_allclose(fd / scale, K / scale, rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize("pairing", ["elastic-rigid", "identical"])
@pytest.mark.parametrize("nu", NUS)
def test_walton_stiffness_is_prop_III_1_closed_form(nu, pairing):
    G, R, dn, c = 3.0e9, 0.02, 4e-6, 0.7
    law = HertzWalton(G=G, nu=nu, mu=0.5, pairing=pairing)
    half = 0.5 if pairing == "identical" else 1.0
    expected = (
        half
        * 4
        * G
        * math.sqrt(R * dn)
        * np.array([[4 / (3 * (2 - nu)), 2 * c / (3 * (2 - nu))], [0.0, 1 / (1 - nu)]])
    )
    np.testing.assert_allclose(law.stiffness(R, dn, c), expected, rtol=1e-14)


def test_linear_spring_and_hertz_coulomb_stiffness_are_diagonal_closed_forms():
    spring = LinearSpring(k_n=5e5, k_t=2e5, mu=0.4)
    np.testing.assert_array_equal(spring.stiffness(0.01, 1e-4, 0.9), [[2e5, 0], [0, 5e5]])
    G, nu, R, dn = 1e9, 0.3, 0.01, 1e-6
    coulomb = HertzCoulomb(G=G, nu=nu, mu=0.4, k_stick=4e8)
    k_nn = 1.5 * 8 * G * math.sqrt(R) / (3 * (1 - nu)) * math.sqrt(dn)
    np.testing.assert_allclose(coulomb.stiffness(R, dn, 0.9), [[4e8, 0], [0, k_nn]], rtol=1e-14)


# ---------------------------------------------------------------------------
# the force laws against classical contact mechanics
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("nu", NUS)
def test_hertz_normal_force_is_classical_hertz_via_youngs_modulus(nu):
    G, R = 0.5e6, 0.03
    dn = np.array([1e-6, 1e-4, 2e-3])
    E = 2 * G * (1 + nu)
    e_star_rigid = E / (1 - nu**2)  # elastic body on a rigid one
    e_star_identical = 1 / (2 * (1 - nu**2) / E)  # two identical elastic bodies
    for pairing, e_star in (("elastic-rigid", e_star_rigid), ("identical", e_star_identical)):
        law = HertzWalton(G=G, nu=nu, mu=0.8, pairing=pairing)
        expected = 4 / 3 * e_star * math.sqrt(R) * dn**1.5
        np.testing.assert_allclose(law.normal_force(R, dn), expected, rtol=1e-13)
        hc = HertzCoulomb(G=G, nu=nu, mu=0.8, pairing=pairing)
        np.testing.assert_allclose(hc.normal_force(R, dn), expected, rtol=1e-13)


@pytest.mark.parametrize("pairing", ["elastic-rigid", "identical"])
@pytest.mark.parametrize("nu", NUS)
def test_walton_force_is_mindlin_stiffness_integrated_along_linear_path(nu, pairing):
    # Mindlin: dF_t/dδt = 8 G* a, a = sqrt(R δn), G* = G/(2-ν) elastic-rigid, halved if identical.
    G, R, dn_end, c = 2.0e9, 0.015, 3e-5, -0.8
    g_star = G / (2 - nu) * (0.5 if pairing == "identical" else 1.0)
    integral, _ = quad(lambda s: 8 * g_star * math.sqrt(R * s) * c, 0.0, dn_end, epsabs=0)
    law = HertzWalton(G=G, nu=nu, mu=1.0, pairing=pairing)
    np.testing.assert_allclose(law.tangential_force(R, dn_end, c * dn_end), integral, rtol=1e-10)


@pytest.mark.parametrize("damping", ["linear", "scaled"])
@pytest.mark.parametrize("kind", KINDS)
def test_damping_adds_b_times_weight_times_rate(kind, damping):
    law = make_law(kind, 0.3, b_n=2.5, b_t=0.7, damping=damping)
    R, dn, dt, v_n, v_t = 0.01, 2e-5, 3e-6, 0.4, -0.3
    w = 1.0 if damping == "linear" else dn
    f_n0, f_t0 = law.normal_force(R, dn), law.tangential_force(R, dn, dt)
    # the difference cancels the elastic part: allow its round-off
    np.testing.assert_allclose(
        law.normal_force(R, dn, v_n) - f_n0, 2.5 * w * v_n, rtol=1e-12, atol=1e-14 * f_n0
    )
    np.testing.assert_allclose(
        law.tangential_force(R, dn, dt, v_t) - f_t0,
        0.7 * w * v_t,
        rtol=1e-12,
        atol=1e-14 * abs(f_t0),
    )


def test_linear_spring_forces_are_linear_and_ignore_radius():
    law = LinearSpring(k_n=1e5, k_t=4e4, mu=0.5)
    assert law.normal_force(123.0, 2e-4) == pytest.approx(20.0, rel=1e-15)
    assert law.tangential_force(0.001, 2e-4, -1e-4) == pytest.approx(-4.0, rel=1e-15)


# ---------------------------------------------------------------------------
# Prop. III.2 and friction numbers (the natural-compliance paper, docs/theory/contact.rst)
# ---------------------------------------------------------------------------


def test_pd_slope_bound_is_6_at_nu_half_and_2_sqrt6_at_nu_zero():
    b_half = HertzWalton(G=1e9, nu=0.5, mu=1.0).pd_slope_bound()
    b_zero = HertzWalton(G=1e9, nu=0.0, mu=1.0).pd_slope_bound()
    assert b_half == pytest.approx(6.0, rel=1e-14)
    assert math.degrees(math.atan(b_half)) == pytest.approx(80.5, abs=0.05)
    assert b_zero == pytest.approx(2 * math.sqrt(6), rel=1e-14)
    assert b_zero == pytest.approx(4.899, abs=5e-4)
    assert math.degrees(math.atan(b_zero)) == pytest.approx(78.5, abs=0.05)


def test_friction_slope_bound_is_1p5_at_nu_half_and_1_at_nu_zero_for_mu_one():
    b_half = HertzWalton(G=1e9, nu=0.5, mu=1.0).slope_bound()
    b_zero = HertzWalton(G=1e9, nu=0.0, mu=1.0).slope_bound()
    assert b_half == pytest.approx(1.5, rel=1e-14)
    assert math.degrees(math.atan(b_half)) == pytest.approx(56.3, abs=0.05)
    assert b_zero == pytest.approx(1.0, rel=1e-14)
    assert math.degrees(math.atan(b_zero)) == pytest.approx(45.0, abs=1e-12)


def test_mu_0p3_gives_force_angle_16p7_deg_and_slope_0p374_at_nu_0p33():
    law = aluminium_6063_t5()
    c_max = law.slope_bound()
    assert c_max == pytest.approx(0.374, abs=5e-4)
    assert math.degrees(math.atan(law.force_ratio(c_max))) == pytest.approx(16.7, abs=0.05)
    # force ratio written out: tan φ = 2c(1-ν)/(2-ν)
    assert law.force_ratio(c_max) == pytest.approx(2 * c_max * 0.67 / 1.67, rel=1e-14)


@pytest.mark.parametrize("pairing", ["elastic-rigid", "identical"])
def test_friction_bound_is_at_most_a_quarter_of_pd_bound_for_mu_le_1(pairing):
    for nu in np.linspace(0.0, 0.5, 51):
        for mu in np.linspace(0.05, 1.0, 20):
            law = HertzWalton(G=1e9, nu=nu, mu=mu, pairing=pairing)
            assert law.slope_bound() <= 0.25 * law.pd_slope_bound() * (1 + 1e-12)
    # the quarter is attained at ν = 0.5, μ = 1
    law = HertzWalton(G=1e9, nu=0.5, mu=1.0, pairing=pairing)
    assert law.slope_bound() / law.pd_slope_bound() == pytest.approx(0.25, rel=1e-14)


@pytest.mark.parametrize("pairing", ["elastic-rigid", "identical"])
@pytest.mark.parametrize("nu", [*NUS, -0.5])
def test_symmetric_stiffness_eigenvalue_changes_sign_exactly_at_pd_bound(nu, pairing):
    law = HertzWalton(G=G_AL, nu=nu, mu=1.0, pairing=pairing)
    bound = law.pd_slope_bound()
    R, dn = 0.01, 1e-6
    for sign in (1.0, -1.0):
        c = sign * bound * np.array([0.0, 0.5, 1 - 1e-6, 1 + 1e-6, 2.0])
        K = law.stiffness(R, dn, c)
        lam = np.linalg.eigvalsh(0.5 * (K + np.swapaxes(K, -1, -2)))
        lam_min = lam[:, 0] / lam[:, 1]
        assert np.all(lam_min[:3] > 0)
        assert np.all(lam_min[3:] < 0)
        at_bound = law.stiffness(R, dn, sign * bound)
        lam_b = np.linalg.eigvalsh(0.5 * (at_bound + at_bound.T))
        assert abs(lam_b[0]) <= 1e-12 * lam_b[1]


@pytest.mark.parametrize("kind", ["coulomb-elastic-rigid", "linear"])
def test_diagonal_laws_have_pd_symmetric_stiffness_for_any_slope(kind):
    law = make_law(kind, 0.3)
    assert law.pd_slope_bound() == math.inf
    K = law.stiffness(0.01, 1e-6, np.array([-1e6, 0.0, 1e6]))
    assert np.all(np.linalg.eigvalsh(0.5 * (K + np.swapaxes(K, -1, -2))) > 0)


@pytest.mark.parametrize("kind", KINDS)
def test_forces_at_the_slope_bound_lie_on_the_friction_cone(kind):
    law = make_law(kind, 0.28, mu=0.45)
    R = 0.02
    dn = np.array([1e-7, 1e-5, 1e-3])
    c_max = law.slope_bound(R, dn)
    f_n = law.normal_force(R, dn)
    f_t = law.tangential_force(R, dn, c_max * dn)
    np.testing.assert_allclose(np.abs(f_t), law.mu * f_n, rtol=1e-13)
    np.testing.assert_allclose(law.force_ratio(c_max, R, dn), law.mu, rtol=1e-13)


def test_hertz_coulomb_bound_needs_radius_and_penetration():
    law = make_law("coulomb-elastic-rigid", 0.3)
    with pytest.raises(ValueError, match="dn"):
        law.slope_bound(R=0.01)
    with pytest.raises(ValueError, match="R"):
        law.slope_bound(dn=1e-6)
    with pytest.raises(ValueError, match="R, dn"):
        law.force_ratio(0.1)


# ---------------------------------------------------------------------------
# inverse law
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("kind", KINDS)
def test_inverse_law_round_trips_forces(kind):
    law = make_law(kind, 0.33, mu=0.6)
    R = np.array([[0.005], [0.03], [0.2]])
    f_n = np.array([0.01, 1.0, 333.615, 5e3])
    f_t = np.array([-0.004, 0.3, -100.0, 2.9e3])
    dn, c = law.penetration(R, f_n, f_t)
    assert dn.shape == c.shape == (3, 4)
    np.testing.assert_allclose(law.normal_force(R, dn), np.broadcast_to(f_n, (3, 4)), rtol=1e-12)
    np.testing.assert_allclose(
        law.tangential_force(R, dn, c * dn), np.broadcast_to(f_t, (3, 4)), rtol=1e-12
    )


def test_inverse_walton_law_is_the_seed_closed_form():
    law = aluminium_6063_t5()
    R, f_n, f_t = 0.01, 333.615, 50.0
    k_n = 8 * G_AL * math.sqrt(R) / (3 * 0.67)
    k_t = 16 * G_AL * math.sqrt(R) / (3 * 1.67)
    dn, c = law.penetration(R, f_n, f_t)
    assert dn == pytest.approx((f_n / k_n) ** (2 / 3), rel=1e-14)
    assert c == pytest.approx(f_t / (k_t * dn**1.5), rel=1e-14)


# ---------------------------------------------------------------------------
# CasADi
# ---------------------------------------------------------------------------

POINTS = [(0.01, 1e-6, 0.2, 3e-3, -2e-3), (0.3, 5e-4, -1.3, -1e-1, 4e-2)]


@pytest.mark.parametrize("damping", ["linear", "scaled"])
@pytest.mark.parametrize("kind", KINDS)
def test_casadi_expressions_evaluate_to_the_numpy_results(kind, damping):
    law = make_law(kind, 0.33, b_n=1.5, b_t=0.2, damping=damping)
    R, dn, c, v_n, v_t, f_n, f_t = (ca.SX.sym(n) for n in ("R", "dn", "c", "vn", "vt", "fn", "ft"))
    dn_pen, c_pen = law.penetration(R, f_n, f_t)
    fun = ca.Function(
        "contact_law",
        [R, dn, c, v_n, v_t, f_n, f_t],
        [
            law.normal_force(R, dn, v_n),
            law.tangential_force(R, dn, c * dn, v_t),
            law.stiffness(R, dn, c),
            dn_pen,
            c_pen,
            law.slope_bound(R, dn),
            law.force_ratio(c, R, dn),
        ],
        ["R", "dn", "c", "dn_dot", "dt_dot", "f_n_given", "f_t_given"],
        ["f_n", "f_t", "K", "dn_inv", "c_inv", "c_max", "tan_phi"],
    )
    for r, d, cc, vn, vt in POINTS:
        fn_num, ft_num = 40.0, -7.0
        out = fun(R=r, dn=d, c=cc, dn_dot=vn, dt_dot=vt, f_n_given=fn_num, f_t_given=ft_num)
        pen = law.penetration(r, fn_num, ft_num)
        expected = {
            "f_n": law.normal_force(r, d, vn),
            "f_t": law.tangential_force(r, d, cc * d, vt),
            "K": law.stiffness(r, d, cc),
            "dn_inv": pen[0],
            "c_inv": pen[1],
            "c_max": law.slope_bound(r, d),
            "tan_phi": law.force_ratio(cc, r, d),
        }
        for name, value in expected.items():
            np.testing.assert_allclose(np.array(out[name]).squeeze(), value, rtol=1e-13)


@pytest.mark.parametrize("kind", KINDS)
def test_casadi_jacobian_of_forces_equals_stiffness(kind):
    law = make_law(kind, 0.25)
    R, dn, dt, c = (ca.SX.sym(n) for n in ("R", "dn", "dt", "c"))
    forces = ca.vertcat(law.tangential_force(R, dn, dt), law.normal_force(R, dn))
    jac = ca.substitute(ca.jacobian(forces, ca.vertcat(dt, dn)), dt, c * dn)
    fun = ca.Function(
        "stiffness_check", [R, dn, c], [jac, law.stiffness(R, dn, c)], ["R", "dn", "c"], ["J", "K"]
    )
    for r, d, cc, _, _ in POINTS:
        out = fun(R=r, dn=d, c=cc)
        np.testing.assert_allclose(np.array(out["J"]), np.array(out["K"]), rtol=1e-13, atol=0)


def test_casadi_mx_inputs_and_numeric_radius_are_supported():
    law = rubber_like()
    dn, c = ca.MX.sym("dn"), ca.MX.sym("c")
    K = law.stiffness(0.02, dn, c)
    assert isinstance(K, ca.MX) and K.shape == (2, 2)
    fun = ca.Function("k_mx", [dn, c], [K, law.normal_force(0.02, dn)], ["dn", "c"], ["K", "f_n"])
    out = fun(dn=1e-3, c=0.4)
    np.testing.assert_allclose(np.array(out["K"]), law.stiffness(0.02, 1e-3, 0.4), rtol=1e-14)
    np.testing.assert_allclose(float(out["f_n"]), law.normal_force(0.02, 1e-3), rtol=1e-14)
    # constant stiffness of a linear spring keeps the symbolic type
    assert isinstance(LinearSpring(1e5, 1e5, 0.3).stiffness(0.01, dn, c), ca.MX)


@pytest.mark.parametrize("kind", KINDS)
def test_casadi_column_vectors_act_elementwise_and_vector_stiffness_is_rejected(kind):
    law = make_law(kind, 0.3, b_n=1.0, b_t=0.5, damping="scaled")
    R, dn, dt, v = (ca.SX.sym(n, 3) for n in ("R", "dn", "dt", "v"))
    fun = ca.Function(
        "forces_k",
        [R, dn, dt, v],
        [law.normal_force(R, dn, v), law.tangential_force(R, dn, dt, v)],
        ["R", "dn", "dt", "v"],
        ["f_n", "f_t"],
    )
    r_num, dn_num = np.array([0.01, 0.02, 0.05]), np.array([1e-6, 3e-5, 2e-4])
    dt_num, v_num = np.array([-2e-7, 0.0, 1e-4]), np.array([0.1, -0.2, 0.0])
    out = fun(R=r_num, dn=dn_num, dt=dt_num, v=v_num)
    np.testing.assert_allclose(
        np.array(out["f_n"]).ravel(), law.normal_force(r_num, dn_num, v_num), rtol=1e-14
    )
    np.testing.assert_allclose(
        np.array(out["f_t"]).ravel(),
        law.tangential_force(r_num, dn_num, dt_num, v_num),
        rtol=1e-14,
        atol=1e-300,
    )
    with pytest.raises(ValueError, match="scalars"):
        law.stiffness(R, dn, 0.1)


def test_numpy_array_mixed_with_casadi_is_rejected():
    with pytest.raises(ValueError, match="R"):
        rubber_like().normal_force(np.array([0.01, 0.02]), ca.SX.sym("dn"))


# ---------------------------------------------------------------------------
# broadcasting and the effective radius
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("kind", KINDS)
def test_methods_broadcast_arrays_of_radius_penetration_and_slope(kind):
    law = make_law(kind, 0.3)
    R = np.full((4, 1, 1), 0.01)
    dn = np.full((1, 3, 1), 1e-5)
    c = np.linspace(-1, 1, 5)
    assert law.normal_force(R, dn).shape == (4, 3, 1)
    assert law.tangential_force(R, dn, c * dn).shape == (4, 3, 5)
    assert law.stiffness(R, dn, c).shape == (4, 3, 5, 2, 2)
    assert law.stiffness(0.01, 1e-5, 0.1).shape == (2, 2)
    assert isinstance(law.normal_force(0.01, 1e-5), float)
    K = law.stiffness(R, dn, c)
    np.testing.assert_allclose(K[2, 1, 3], law.stiffness(0.01, 1e-5, c[3]), rtol=1e-15)


def test_effective_radius_is_r_on_flat_features_elementwise():
    rho = np.array([np.inf, 0.08, 0.03, np.inf])
    r = 0.03
    R = effective_radius(rho, r)
    np.testing.assert_array_equal(R[[0, 3]], [0.03, 0.03])
    np.testing.assert_allclose(R[1:3], [0.08 * 0.03 / 0.11, 0.015], rtol=1e-15)
    assert effective_radius(math.inf, 0.02) == 0.02
    assert effective_radius(0.1, 0.1) == pytest.approx(0.05, rel=1e-15)
    np.testing.assert_allclose(effective_radius(rho[:, None], np.array([0.01, 0.02])).shape, (4, 2))


def test_effective_radius_accepts_casadi_radius_and_curvature_form_agrees():
    r = ca.SX.sym("r")
    assert effective_radius(math.inf, r) is r
    rho = ca.SX.sym("rho")
    fun = ca.Function("R_eff", [rho, r], [effective_radius(rho, r)], ["rho", "r"], ["R"])
    assert float(fun(rho=0.08, r=0.03)["R"]) == pytest.approx(0.08 * 0.03 / 0.11, rel=1e-15)
    fun_inf = ca.Function("R_inf", [r], [effective_radius(0.08, r)], ["r"], ["R"])
    assert float(fun_inf(r=0.03)["R"]) == pytest.approx(0.08 * 0.03 / 0.11, rel=1e-14)
    kappa = np.array([0.0, 12.5, 1 / 0.03])
    np.testing.assert_allclose(
        effective_radius_from_curvature(kappa, 0.03),
        effective_radius(np.array([np.inf, 0.08, 0.03]), 0.03),
        rtol=1e-15,
    )
    k_sym = ca.SX.sym("kappa")
    fun_k = ca.Function(
        "R_kappa", [k_sym], [effective_radius_from_curvature(k_sym, 0.03)], ["kappa"], ["R"]
    )
    assert float(fun_k(kappa=12.5)["R"]) == pytest.approx(0.08 * 0.03 / 0.11, rel=1e-14)


@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda: effective_radius(-0.1, 0.03), "rho"),
        (lambda: effective_radius(0.1, 0.0), "r"),
        (lambda: effective_radius_from_curvature(-1.0, 0.03), "kappa"),
        (lambda: rubber_like().normal_force(0.01, -1e-6), "dn"),
        (lambda: rubber_like().stiffness(0.0, 1e-6, 0.1), "R"),
        (lambda: rubber_like().penetration(0.01, 0.0, 1.0), "f_n"),
        (lambda: rubber_like().tangential_force(0.01, np.array([1e-6, np.nan]), 0.0), "dn"),
    ],
)
def test_invalid_state_raises_value_error_naming_it(call, name):
    with pytest.raises(ValueError, match=rf"\b{name}\b"):
        call()


# ---------------------------------------------------------------------------
# parameters
# ---------------------------------------------------------------------------

GOOD = {
    HertzWalton: {"G": 1e9, "nu": 0.3, "mu": 0.5},
    HertzCoulomb: {"G": 1e9, "nu": 0.3, "mu": 0.5},
    LinearSpring: {"k_n": 1e5, "k_t": 1e5, "mu": 0.5},
}
BAD = [
    (HertzWalton, "G", 0.0),
    (HertzWalton, "G", -1.0),
    (HertzWalton, "G", math.nan),
    (HertzWalton, "nu", 0.51),
    (HertzWalton, "nu", -1.0),
    (HertzWalton, "mu", 0.0),
    (HertzWalton, "mu", "high"),
    (HertzWalton, "b_n", -1e-3),
    (HertzWalton, "b_t", -1.0),
    (HertzWalton, "damping", "cubic"),
    (HertzWalton, "pairing", "rigid-rigid"),
    (HertzCoulomb, "k_stick", 0.0),
    (HertzCoulomb, "G", -5.0),
    (HertzCoulomb, "nu", 0.7),
    (HertzCoulomb, "pairing", "elastic"),
    (HertzCoulomb, "b_n", -2.0),
    (LinearSpring, "k_n", 0.0),
    (LinearSpring, "k_t", -1.0),
    (LinearSpring, "mu", -0.1),
    (LinearSpring, "damping", "quadratic"),
    (LinearSpring, "b_t", -0.5),
]


@pytest.mark.parametrize(("cls", "name", "value"), BAD)
def test_invalid_parameter_raises_value_error_naming_it(cls, name, value):
    kwargs = {**GOOD[cls], name: value}
    with pytest.raises(ValueError, match=rf"{cls.__name__}: {name}\b.*{value!s}"):
        cls(**kwargs)


def test_laws_are_frozen_and_describe_their_parameters():
    law = HertzWalton(G=1e9, nu=0.3, mu=0.5, b_n=2, damping="scaled", pairing="identical")
    with pytest.raises(AttributeError):
        law.G = 2e9  # type: ignore[misc]
    assert law.describe() == {
        "law": "HertzWalton",
        "G": 1e9,
        "nu": 0.3,
        "mu": 0.5,
        "b_n": 2.0,
        "b_t": 0.0,
        "damping": "scaled",
        "pairing": "identical",
    }
    assert isinstance(law.describe()["b_n"], float)
    assert HertzCoulomb(G=1e9, nu=0.3, mu=0.5).describe()["k_stick"] == 1e6
    assert set(LinearSpring(1e5, 2e5, 0.3).describe()) == {
        "law",
        "k_n",
        "k_t",
        "mu",
        "b_n",
        "b_t",
        "damping",
    }


def test_seed_parameter_sets():
    al = aluminium_6063_t5()
    assert (al.G, al.nu, al.mu, al.b_n, al.b_t) == (25.86e9, 0.33, 0.3, 1.0, 0.01)
    assert (al.damping, al.pairing) == ("linear", "elastic-rigid")
    rub = rubber_like()
    assert (rub.G, rub.nu, rub.mu, rub.b_n, rub.b_t) == (0.5e6, 0.47, 0.8, 100.0, 100.0)
    assert aluminium_6063_t5(pairing="identical").pairing == "identical"
