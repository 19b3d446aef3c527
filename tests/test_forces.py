"""Tests of codesign.forces against independent references.

References: closed forms worked out in the docstrings (antipodal grasps, a disk
held at a horizontal diameter under gravity, a three-finger grasp's wrench hull),
scipy's SLSQP on the same problem written in world force components, an SLSQP
min-max force problem, the contact law evaluated forwards, and the general
wrench-space force-closure test against Bloss's (1993) two-contact test.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import minimize

from codesign.contact import HertzCoulomb, HertzWalton, LinearSpring, effective_radius
from codesign.forces import (
    ContactLoading,
    ForceDistribution,
    contact_loading,
    distribute_forces,
    distribute_forces_batch,
    ferrari_canny,
    force_closure,
    friction_limit,
    grasp_quality,
    gravity_wrench,
    preselect,
    primitive_wrenches,
    two_contact_force_closure,
)

R_DISK = 0.05  # [m]


def on_circle(angles_deg, radius=R_DISK):
    """Points and outward normals of a circle at the given polar angles [deg]."""
    a = np.radians(np.asarray(angles_deg, dtype=float))
    nu = np.column_stack([np.cos(a), np.sin(a)])
    return radius * nu, nu


def on_ellipse(rng, k, a=0.12, b=0.08):
    """k random points and outward normals of an ellipse with semi-axes a, b [m]."""
    s = rng.uniform(0, 2 * np.pi, k)
    p = np.column_stack([a * np.cos(s), b * np.sin(s)])
    nu = np.column_stack([np.cos(s) / a, np.sin(s) / b])
    return p, nu / np.linalg.norm(nu, axis=1, keepdims=True)


def slsqp_reference(p, nu, wrench, mu, f_min, f_max):
    """Independent solve: variables are the world components (F_x, F_y) of each force."""
    k = len(p)
    n = -nu
    t = np.column_stack([-n[:, 1], n[:, 0]])
    bal = np.zeros((3, 2 * k))
    bal[0, 0::2], bal[1, 1::2] = 1.0, 1.0
    bal[2, 0::2], bal[2, 1::2] = -p[:, 1], p[:, 0]  # p × F
    nn, tt = np.zeros((k, 2 * k)), np.zeros((k, 2 * k))
    for i in range(k):
        nn[i, 2 * i : 2 * i + 2], tt[i, 2 * i : 2 * i + 2] = n[i], t[i]
    g = np.vstack([mu * nn - tt, mu * nn + tt, nn])
    h = np.concatenate([np.zeros(2 * k), np.full(k, f_min)])
    cons = [
        {"type": "eq", "fun": lambda f: bal @ f + wrench, "jac": lambda f: bal},
        {"type": "ineq", "fun": lambda f: g @ f - h, "jac": lambda f: g},
    ]
    if np.isfinite(f_max):

        def disc_jac(f):
            jac = np.zeros((k, 2 * k))
            for i in range(k):
                jac[i, 2 * i : 2 * i + 2] = -2 * f[2 * i : 2 * i + 2]
            return jac

        cons.append(
            {
                "type": "ineq",
                "fun": lambda f: f_max**2 - np.sum(f.reshape(k, 2) ** 2, axis=1),
                "jac": disc_jac,
            }
        )
    res = minimize(
        lambda f: f @ f,
        (n * max(f_min, 1.0)).ravel(),
        jac=lambda f: 2 * f,
        constraints=cons,
        method="SLSQP",
        options={"ftol": 1e-14, "maxiter": 1000},
    )
    return res.x.reshape(k, 2), res.fun


# ---------------------------------------------------------------------------
# force closure and ε
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("mu", [0.01, 0.3, 1.0])
def test_square_grasped_at_opposite_face_centres_is_in_force_closure(mu):
    p = np.array([[0.04, 0.0], [-0.04, 0.0]])
    nu = np.array([[1.0, 0.0], [-1.0, 0.0]])
    assert force_closure(p, nu, mu)
    assert two_contact_force_closure(p[0], nu[0], p[1], nu[1], mu)
    assert ferrari_canny(p, nu, mu) > 0


def test_antipodal_points_of_a_circle_without_friction_are_not_in_force_closure():
    p, nu = on_circle([0, 180])
    assert not force_closure(p, nu, 0.0)
    assert not two_contact_force_closure(p[0], nu[0], p[1], nu[1], 0.0)
    assert ferrari_canny(p, nu, 0.0) == 0.0


def test_two_contact_test_agrees_with_the_general_wrench_space_test():
    rng = np.random.default_rng(4)
    verdicts = []
    for trial in range(120):
        if trial % 2:  # arbitrary points and normals (also grasps from inside)
            p = rng.uniform(-0.05, 0.05, (2, 2))
            angles = rng.uniform(0, 2 * np.pi, 2)
            nu = np.column_stack([np.cos(angles), np.sin(angles)])
        else:
            p, nu = on_ellipse(rng, 2)
        mu = rng.uniform(0.0, 1.2, 2)
        seed_004 = two_contact_force_closure(p[0], nu[0], p[1], nu[1], mu)
        assert seed_004 == force_closure(p, nu, mu)
        assert seed_004 == (ferrari_canny(p, nu, mu) > 0)
        verdicts.append(seed_004)
    assert 8 < sum(verdicts) < 112  # both outcomes exercised


@pytest.mark.parametrize("mu", [0.5, 1.5])
def test_ferrari_canny_matches_hand_computation_for_three_contacts_120_degrees_apart(mu):
    r"""Three contacts 120° apart on a disk, friction μ, torque scale L = R.

    With ν_i radial, n_i = −ν_i and t_i = Ĵ n_i: p_i × n_i = 0 and
    p_i × t_i = −R, so the edge e = n_i + s μ t_i (s = ±1) has normalised torque
    −s μ. The six primitive wrenches form two equilateral triangles of
    circumradius ρ = √(1 + μ²): at τ = +μ the vertices point at θ_i − φ and at
    τ = −μ at θ_i + φ (φ = atan μ, θ_i the directions of n_i). For φ < 60° the
    hull has the two triangles as faces (distance μ) and six side triangles, each
    an edge of one triangle and the nearest vertex of the other. In the plane
    through the origin perpendicular to the top edge T0T1 (x along its mid
    direction) the edge is the point (ρ/2, μ) and the bottom vertex B0 is
    (X_b, −μ) with X_b = ρ cos(60° − 2φ) = (½(1 − μ²) + √3 μ)/ρ; the distance
    of the origin to the line through them is

    .. math:: ε_{side} = μ (ρ/2 + X_b) / \sqrt{(X_b − ρ/2)^2 + 4 μ^2},

    and ε = min(μ, ε_side): μ = 0.5 → 0.5 (pure torque binds);
    μ = 1.5 → 0.99587 (a side face binds).
    """
    rho = math.sqrt(1 + mu**2)
    x_b = (0.5 * (1 - mu**2) + math.sqrt(3) * mu) / rho
    eps_side = mu * (rho / 2 + x_b) / math.sqrt((x_b - rho / 2) ** 2 + 4 * mu**2)
    expected = min(mu, eps_side)
    for radius in (0.02, 0.3):  # ε is scale-free with L = max |p_i| = R
        p, nu = on_circle([90, 210, 330], radius)
        np.testing.assert_allclose(ferrari_canny(p, nu, mu), expected, rtol=1e-12)
    np.testing.assert_allclose(expected, 0.5 if mu == 0.5 else 0.995866421830, rtol=1e-11)
    quality = grasp_quality(p, nu, mu)
    assert quality.force_closure and quality.torque_scale == 0.3


def test_ferrari_canny_scales_torques_by_the_given_length():
    """Doubling L halves every torque coordinate; for μ = 0.5 ε = μ R / L (top face)."""
    p, nu = on_circle([90, 210, 330])
    np.testing.assert_allclose(ferrari_canny(p, nu, 0.5, torque_scale=2 * R_DISK), 0.25)
    w = primitive_wrenches(p, nu, 0.5, torque_scale=R_DISK)
    np.testing.assert_allclose(np.abs(w[:, 2]), 0.5, rtol=1e-12)


def test_epsilon_is_positive_exactly_when_the_lp_finds_force_closure():
    rng = np.random.default_rng(8)
    closures = []
    for _ in range(60):
        p, nu = on_ellipse(rng, int(rng.integers(2, 5)))
        mu = rng.uniform(0.0, 0.8)
        fc = force_closure(p, nu, mu)
        assert fc == (ferrari_canny(p, nu, mu) > 1e-12)
        closures.append(fc)
    assert 5 < sum(closures) < 55


# ---------------------------------------------------------------------------
# force distribution: closed forms
# ---------------------------------------------------------------------------


def test_antipodal_contacts_without_load_press_with_f_min_and_no_friction():
    p, nu = on_circle([0, 180])
    res = distribute_forces(p, nu, None, 0.5, 2.0, 100.0)
    assert res.feasible and res.status == "optimal" and res.reason == "feasible"
    np.testing.assert_allclose(res.f_n, [2.0, 2.0], rtol=1e-12)
    np.testing.assert_allclose(res.f_t, [0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(res.forces, [[-2.0, 0.0], [2.0, 0.0]], atol=1e-12)
    np.testing.assert_allclose(res.objective, 8.0, rtol=1e-12)


@pytest.mark.parametrize("mu", [5.0, 0.3])
def test_gravity_on_a_disk_held_at_a_horizontal_diameter_matches_the_closed_form(mu):
    """Contacts at (±R, 0): n_1 = (−1, 0), t_1 = (0, −1); n_2 = (1, 0), t_2 = (0, 1).

    x-balance: f_n2 − f_n1 = 0; y-balance: −f_t1 + f_t2 = m g; moment:
    −R (f_t1 + f_t2) = 0. So f_t = (−m g/2, +m g/2) (both push up) and
    min Σ(f_n² + f_t²) takes the least normal force the cones allow:
    f_n = max(f_min, m g/(2μ)) on both.
    """
    mass, g, f_min = 0.4, 9.81, 1.0
    p, nu = on_circle([0, 180])
    res = distribute_forces(p, nu, gravity_wrench(mass, (0.0, -g)), mu, f_min, np.inf)
    w = mass * g
    f_n = max(f_min, w / (2 * mu))
    np.testing.assert_allclose(res.f_t, [-w / 2, w / 2], rtol=1e-10)
    np.testing.assert_allclose(res.f_n, [f_n, f_n], rtol=1e-10)
    np.testing.assert_allclose(res.forces.sum(axis=0), [0.0, w], atol=1e-10)


def test_one_support_contact_carries_the_weight_through_the_centre():
    """A disk resting on one pad below its centre: F = (0, m g), f_n = m g, f_t = 0; a
    moment cannot be carried by a single contact whose line passes through the centre."""
    p, nu = np.array([[0.0, -R_DISK]]), np.array([[0.0, -1.0]])
    res = distribute_forces(p, nu, gravity_wrench(0.5), 0.5, 0.1, 100.0)
    np.testing.assert_allclose([res.f_n[0], res.f_t[0]], [0.5 * 9.81, 0.0], atol=1e-12)
    twisted = distribute_forces(p, nu, [0.0, -4.905, 0.1], 0.5, 0.1, 100.0)
    assert not twisted.feasible and twisted.reason.startswith("friction cones")


def test_pure_moment_on_antipodal_contacts_is_carried_by_friction():
    """Moment balance −R (f_t1 + f_t2) + M = 0 and −f_t1 + f_t2 = 0: f_t = M/(2R) each."""
    moment = 0.02  # [N m]
    p, nu = on_circle([0, 180])
    res = distribute_forces(p, nu, [0.0, 0.0, moment], 1.0, 0.1, np.inf)
    np.testing.assert_allclose(res.f_t, [moment / (2 * R_DISK)] * 2, rtol=1e-10)
    np.testing.assert_allclose(res.f_n, [moment / (2 * R_DISK)] * 2, rtol=1e-10)  # f_t ≤ μ f_n


def test_load_beyond_f_max_is_infeasible_and_just_enough_f_max_is_feasible():
    """Same disk, μ = 0.5: the least force magnitude is (m g/2)√(1 + 1/μ²) = 10.968 N."""
    mass, mu = 1.0, 0.5
    p, nu = on_circle([0, 180])
    need = 0.5 * mass * 9.81 * math.sqrt(1 + 1 / mu**2)
    wrench = gravity_wrench(mass)
    short = distribute_forces(p, nu, wrench, mu, 0.5, need * (1 - 1e-6))
    assert not short.feasible and short.status == "infeasible"
    assert short.reason.startswith("exceeds f_max")
    assert np.all(np.isnan(short.f_n)) and math.isnan(short.objective)
    # two contacts: the interval of the internal force is empty (closed form)
    assert short.solver == "closed_form"
    enough = distribute_forces(p, nu, wrench, mu, 0.5, need * (1 + 1e-6))
    assert enough.feasible
    np.testing.assert_allclose(np.hypot(enough.f_n, enough.f_t), need, rtol=1e-9)


def test_load_pulling_out_of_a_v_is_infeasible_because_of_the_friction_cones():
    """Contacts at 225° and 315° can only push the disk upwards; an upward load cannot
    be balanced for any f_max."""
    p, nu = on_circle([225, 315])
    res = distribute_forces(p, nu, [0.0, 10.0, 0.0], 0.3, 1.0, np.inf)
    assert not res.feasible and res.reason.startswith("friction cones cannot balance")
    frictionless = distribute_forces(*on_circle([0, 180]), [0.0, -1.0, 0.0], 0.0, 1.0, 1e3)
    assert not frictionless.feasible and frictionless.reason.startswith("friction cones")


def test_f_min_above_f_max_is_a_result_and_negative_f_max_an_error():
    p, nu = on_circle([0, 180])
    res = distribute_forces(p, nu, None, 0.5, 5.0, 2.0)
    assert not res.feasible and res.reason == "f_min > f_max"
    with pytest.raises(ValueError, match="f_max"):
        distribute_forces(p, nu, None, 0.5, 1.0, -2.0)


# ---------------------------------------------------------------------------
# force distribution: against scipy
# ---------------------------------------------------------------------------


def test_force_distribution_matches_scipy_slsqp_on_random_combinations():
    rng = np.random.default_rng(11)
    compared = 0
    for _ in range(50):
        k = int(rng.integers(2, 5))
        p, nu = on_ellipse(rng, k)
        wrench = np.array([*rng.normal(0, 5, 2), rng.normal(0, 0.3)])
        mu, f_min = rng.uniform(0.2, 1.0), rng.uniform(0.1, 2.0)
        f_max = np.inf if rng.random() < 0.5 else rng.uniform(10, 40)
        res = distribute_forces(p, nu, wrench, mu, f_min, f_max)
        if not res.feasible:
            continue
        forces, objective = slsqp_reference(p, nu, wrench, mu, f_min, f_max)
        np.testing.assert_allclose(res.objective, objective, rtol=1e-6)
        np.testing.assert_allclose(res.forces, forces, atol=1e-6 * np.abs(forces).max())
        compared += 1
    assert compared >= 15


def test_force_distribution_with_an_active_f_max_matches_scipy_slsqp():
    """f_max below the largest force of the unlimited optimum: the disc is active."""
    rng = np.random.default_rng(12)
    exact = 0
    for _ in range(40):
        p, nu = on_ellipse(rng, int(rng.integers(3, 5)))
        wrench = np.array([*rng.normal(0, 5, 2), rng.normal(0, 0.3)])
        mu, f_min = rng.uniform(0.3, 1.0), rng.uniform(0.1, 1.0)
        free = distribute_forces(p, nu, wrench, mu, f_min, np.inf)
        if not free.feasible:
            continue
        f_max = rng.uniform(0.7, 1.0) * np.hypot(free.f_n, free.f_t).max()
        res = distribute_forces(p, nu, wrench, mu, f_min, f_max)
        if not res.feasible:
            continue
        forces, objective = slsqp_reference(p, nu, wrench, mu, f_min, f_max)
        np.testing.assert_allclose(res.objective, objective, rtol=1e-6)
        np.testing.assert_allclose(res.forces, forces, atol=1e-6 * np.abs(forces).max())
        assert np.all(np.hypot(res.f_n, res.f_t) <= f_max * (1 + 1e-8))
        exact += res.solver == "ipopt"
    assert exact >= 3


def slsqp_min_max_force(p, nu, wrench, mu, f_min):
    """Independent min over distributions of max_i |F_i| (variables f_n, f_t and the bound)."""
    k = len(p)
    n = -nu
    t = np.column_stack([-n[:, 1], n[:, 0]])

    def forces(z):
        return z[0 : 2 * k : 2, None] * n + z[1 : 2 * k : 2, None] * t

    def moment(z):
        f = forces(z)
        return np.sum(p[:, 0] * f[:, 1] - p[:, 1] * f[:, 0]) + wrench[2]

    def cones(z):
        fn, ft = z[0 : 2 * k : 2], z[1 : 2 * k : 2]
        return np.concatenate([mu * fn - ft, mu * fn + ft, fn - f_min])

    cons = [
        {"type": "eq", "fun": lambda z: forces(z).sum(axis=0) + wrench[:2]},
        {"type": "eq", "fun": moment},
        {"type": "ineq", "fun": cones},
        {"type": "ineq", "fun": lambda z: z[-1] ** 2 - np.sum(forces(z) ** 2, axis=1)},
    ]
    z0 = np.concatenate([np.ravel(np.column_stack([np.full(k, 50.0), np.zeros(k)])), [100.0]])
    options = {"ftol": 1e-12, "maxiter": 500}
    bounds = [(None, None)] * (2 * k) + [(0.0, None)]
    return minimize(
        lambda z: z[-1], z0, bounds=bounds, constraints=cons, method="SLSQP", options=options
    )


def test_f_max_verdicts_agree_with_the_min_max_force_by_slsqp():
    """Feasible iff min over distributions of max_i |F_i| (an SLSQP solve) ≤ f_max."""
    rng = np.random.default_rng(13)
    verdicts = []
    for _ in range(16):
        p, nu = on_ellipse(rng, 3)
        wrench = np.array([*rng.normal(0, 5, 2), 0.0])
        mu, f_min = 0.6, 0.5
        if not distribute_forces(p, nu, wrench, mu, f_min, np.inf).feasible:
            continue
        sol = slsqp_min_max_force(p, nu, wrench, mu, f_min)
        if not sol.success:
            continue
        for factor in (1 - 1e-4, 1 + 1e-4):
            res = distribute_forces(p, nu, wrench, mu, f_min, factor * sol.x[-1])
            assert res.feasible == (factor > 1)
            verdicts.append(res.feasible)
    assert len(verdicts) >= 8


def test_two_contact_closed_form_matches_scipy_slsqp_with_active_limits():
    """Random k = 2 grasps: the optimum by SLSQP, and f_max just below / above the least
    max |F_i| (SLSQP's min-max force) gives infeasible / feasible with the disc active."""
    rng = np.random.default_rng(14)
    compared = edges = 0
    for _ in range(200):
        p, nu = on_ellipse(rng, 2)
        wrench = np.array([*rng.normal(0, 5, 2), rng.normal(0, 0.3)])
        mu, f_min = rng.uniform(0.3, 1.0), rng.uniform(0.1, 1.0)
        res = distribute_forces(p, nu, wrench, mu, f_min, np.inf)
        assert res.solver == "closed_form"
        if not res.feasible:
            continue
        forces, objective = slsqp_reference(p, nu, wrench, mu, f_min, np.inf)
        np.testing.assert_allclose(res.objective, objective, rtol=1e-6)
        np.testing.assert_allclose(res.forces, forces, atol=1e-6 * np.abs(forces).max())
        compared += 1
        sol = slsqp_min_max_force(p, nu, wrench, mu, f_min)
        if edges >= 8 or not sol.success:
            continue
        short = distribute_forces(p, nu, wrench, mu, f_min, (1 - 1e-4) * sol.x[-1])
        assert not short.feasible and short.reason.startswith("exceeds f_max")
        f_max = (1 + 1e-4) * sol.x[-1]
        tight = distribute_forces(p, nu, wrench, mu, f_min, f_max)
        assert tight.feasible
        forces, objective = slsqp_reference(p, nu, wrench, mu, f_min, f_max)
        np.testing.assert_allclose(tight.objective, objective, rtol=1e-6)
        assert np.hypot(tight.f_n, tight.f_t).max() <= f_max * (1 + 1e-9)
        edges += 1
    assert compared >= 15 and edges >= 5


def test_two_contact_closed_form_agrees_with_the_general_qp_lp_path(monkeypatch):
    """The same batch with the closed form switched off (DAQP, HiGHS, IPOPT) agrees."""
    import codesign.forces._distribution as dist

    rng = np.random.default_rng(15)
    m = 200
    pts, nrm = zip(*(on_ellipse(rng, 2) for _ in range(m)), strict=True)
    wrenches = np.column_stack([rng.normal(0, 5, (m, 2)), rng.normal(0, 0.3, m)])
    mu = rng.uniform(0.2, 1.0, (m, 1)) * np.ones((m, 2))
    args = (np.array(pts), np.array(nrm), wrenches, mu, 0.5, rng.uniform(5, 30, (m, 2)))
    closed = distribute_forces_batch(*args)
    monkeypatch.setattr(dist, "_two_contacts",
                        lambda a, b, mu, lo, hi: (np.full((len(a), 4), np.nan),
                                                  np.full(len(a), -1)))  # fmt: skip
    general = distribute_forces_batch(*args)
    assert set(closed.solver) == {"closed_form"} and "closed_form" not in set(general.solver)
    np.testing.assert_array_equal(closed.feasible, general.feasible)
    np.testing.assert_array_equal(closed.reason, general.reason)
    assert 20 <= closed.feasible.sum() <= m - 20  # both verdicts are exercised
    ok = closed.feasible
    np.testing.assert_allclose(closed.objective[ok], general.objective[ok], rtol=1e-7)
    np.testing.assert_allclose(closed.forces[ok], general.forces[ok], atol=1e-6)


def test_batch_matches_single_calls_with_per_combination_wrenches():
    rng = np.random.default_rng(5)
    m, k = 40, 3
    pts = np.empty((m, k, 2))
    nrm = np.empty((m, k, 2))
    for j in range(m):
        pts[j], nrm[j] = on_ellipse(rng, k)
    wrenches = rng.normal(0, 3, (m, 3)) * [1, 1, 0.05]
    batch = distribute_forces_batch(pts, nrm, wrenches, 0.7, 0.5, 30.0)
    assert len(batch) == m and batch.f_n.shape == (m, k) and batch.forces.shape == (m, k, 2)
    for j in range(m):
        single = distribute_forces(pts[j], nrm[j], wrenches[j], 0.7, 0.5, 30.0)
        item = batch[j]
        assert isinstance(item, ForceDistribution)
        assert item.feasible == single.feasible and item.reason == single.reason
        np.testing.assert_allclose(item.forces, single.forces, rtol=1e-9, atol=1e-12)
    assert 0 < batch.feasible.sum() < m
    ok = np.flatnonzero(batch.feasible)
    total = batch.forces[ok].sum(axis=1) + wrenches[ok, :2]
    np.testing.assert_allclose(total, 0.0, atol=1e-9)


# ---------------------------------------------------------------------------
# pre-selection
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("k", [2, 3])
@pytest.mark.parametrize("loaded", [False, True])
def test_preselect_never_rejects_a_feasible_combination(k, loaded):
    rng = np.random.default_rng(20 + k + 10 * loaded)
    m = 150
    pts, nrm = np.empty((m, k, 2)), np.empty((m, k, 2))
    for j in range(m):
        pts[j], nrm[j] = on_ellipse(rng, k)
    wrench = rng.normal(0, 4, (m, 3)) * [1, 1, 0.05] if loaded else None
    mu = rng.uniform(0.1, 0.9, (m, k))
    batch = distribute_forces_batch(pts, nrm, wrench, mu, 0.5, 25.0)
    kept = preselect(pts, nrm, mu, wrench, f_min=0.5)
    assert np.all(kept.feasible[batch.feasible])
    assert batch.feasible.sum() >= 10 and (~kept.feasible).sum() >= 10


def test_preselect_two_contact_test_is_exact_for_zero_load():
    """k = 2, no load, f_max = ∞: feasible iff the contact line lies in both closed cones."""
    rng = np.random.default_rng(21)
    m = 200
    pts, nrm = np.empty((m, 2, 2)), np.empty((m, 2, 2))
    for j in range(m):
        pts[j], nrm[j] = on_ellipse(rng, 2)
    kept = preselect(pts, nrm, 0.4)
    batch = distribute_forces_batch(pts, nrm, None, 0.4, 1.0, np.inf)
    np.testing.assert_array_equal(kept.feasible, batch.feasible)
    assert 10 < kept.feasible.sum() < m - 10


def test_preselect_rejects_clearly_impossible_combinations():
    v = on_circle([225, 315])
    out = preselect(*v, 0.3, wrench=[0.0, 10.0, 0.0])
    assert not out.feasible[0] and "balance the load" in out.reasons[0]
    out = preselect(*on_circle([0, 90]), 0.1)
    assert not out.feasible[0] and "friction cone" in out.reasons[0]
    three = preselect(*on_circle([0, 20, 40]), 0.2)
    assert not three.feasible[0]
    assert preselect(*on_circle([0, 180]), 0.1).feasible[0]


# ---------------------------------------------------------------------------
# contact loading
# ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    "law",
    [
        HertzWalton(G=0.5e6, nu=0.47, mu=0.8),
        HertzCoulomb(G=0.5e6, nu=0.47, mu=0.8, k_stick=2e4),
        LinearSpring(k_n=2e4, k_t=1e4, mu=0.8),
    ],
    ids=type,
)
def test_contact_loading_round_trips_through_the_contact_law(law):
    p = np.array([[0.05, 0.0], [-0.03, 0.04]])
    nu = np.array([[1.0, 0.0], [-0.6, 0.8]])
    rho = np.array([0.05, np.inf])  # curved, flat
    r, f_n, f_t = 0.03, np.array([3.0, 5.0]), np.array([0.8, -1.5])
    out = contact_loading(law, p, nu, rho, r, f_n, f_t)
    assert isinstance(out, ContactLoading)
    R = np.array([0.05 * r / (0.05 + r), r])
    np.testing.assert_allclose(out.R, R, rtol=1e-14)
    np.testing.assert_allclose(law.normal_force(R, out.dn), f_n, rtol=1e-12)
    np.testing.assert_allclose(law.tangential_force(R, out.dn, out.c * out.dn), f_t, rtol=1e-12)
    centre = p[0] - rho[0] * nu[0]  # curved: |x_cc − y_cc| = ρ + r − δn
    np.testing.assert_allclose(
        np.linalg.norm(out.pad_centres[0] - centre), rho[0] + r - out.dn[0], rtol=1e-14
    )
    np.testing.assert_allclose(nu[1] @ (out.pad_centres[1] - p[1]), r - out.dn[1], rtol=1e-14)
    np.testing.assert_allclose(nu[1] @ (out.start_centres[1] - p[1]), r, rtol=1e-14)  # touch
    np.testing.assert_allclose(np.linalg.norm(out.approach, axis=1), 1.0, rtol=1e-14)
    step = out.pad_centres - out.start_centres  # = δn n + δt t
    np.testing.assert_allclose(np.sum(step * out.normals, axis=1), out.dn, rtol=1e-12)
    np.testing.assert_allclose(np.sum(step * out.tangents, axis=1), out.dt, rtol=1e-12)
    cross = step[:, 0] * out.approach[:, 1] - step[:, 1] * out.approach[:, 0]
    np.testing.assert_allclose(cross, 0.0, atol=1e-12 * np.abs(step).max())
    assert np.all(out.within_friction) and np.all(out.positive_definite)


def test_contact_loading_flags_a_slope_beyond_friction():
    law = LinearSpring(k_n=2e4, k_t=1e4, mu=0.5)  # f_t/f_n = c k_t/k_n: c = 2 f_t/f_n
    out = contact_loading(law, [[0.0, 0.05]], [[0.0, 1.0]], [np.inf], 0.01, [2.0], [1.5])
    np.testing.assert_allclose(out.c, [1.5], rtol=1e-12)
    assert not out.within_friction[0]


# ---------------------------------------------------------------------------
# friction limit, gravity, input checks
# ---------------------------------------------------------------------------


def test_friction_limit_takes_the_smallest_of_coulomb_walton_and_pd_bounds():
    """Hertz–Walton: force_ratio(slope_bound) = μ. PD bound c* = 2√(3(2−ν)/(1−ν));
    at a fraction φ its force ratio is 2 φ c* (1−ν)/(2−ν) = 4φ√(3(1−ν)/(2−ν))."""
    nu = 0.33
    law = HertzWalton(G=1e6, nu=nu, mu=0.8)
    lim = friction_limit(law, friction_margin=0.9)
    np.testing.assert_allclose([lim.mu_eff, lim.walton], [0.72, 0.8], rtol=1e-14)
    assert lim.binding == "coulomb"
    sticky = friction_limit(HertzWalton(G=1e6, nu=nu, mu=3.0), pd_fraction=0.5)
    pd = 4 * 0.5 * math.sqrt(3 * (1 - nu) / (2 - nu))
    np.testing.assert_allclose(sticky.mu_eff, pd, rtol=1e-14)
    assert sticky.binding == "positive_definite"
    assert math.isinf(friction_limit(LinearSpring(k_n=1, k_t=1, mu=0.4)).positive_definite)
    coulomb = friction_limit(HertzCoulomb(G=1e6, nu=nu, mu=0.4))  # state-dependent bound
    np.testing.assert_allclose([coulomb.mu_eff, coulomb.walton], [0.4, 0.4], rtol=1e-14)


def test_gravity_wrench_is_expressed_in_the_body_frame():
    """Body turned by +90°: world down (0, −g) is −x in the body frame; no moment."""
    np.testing.assert_allclose(gravity_wrench(2.0, (0.0, -9.81), math.pi / 2), [-19.62, 0, 0],
                               atol=1e-12)  # fmt: skip


@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda: distribute_forces(np.zeros((2, 3)), np.zeros((2, 3)), None, 0.5, 1, 10), "points"),
        (lambda: distribute_forces([[0, 0.1], [0, -0.1]], [[0, 1.0]], None, 0.5, 1, 10), "normals"),
        (
            lambda: distribute_forces(
                [[0, 0.1], [0, -0.1]], [[0, 2.0], [0, -1.0]], None, 0.5, 1, 10
            ),
            "normals",
        ),
        (lambda: distribute_forces(*on_circle([0, 180]), [1.0, 2.0], 0.5, 1, 10), "wrench"),
        (lambda: distribute_forces(*on_circle([0, 180]), None, [0.5, 0.5, 0.5], 1, 10), "mu_eff"),
        (lambda: distribute_forces(*on_circle([0, 180]), None, -0.1, 1, 10), "mu_eff"),
        (lambda: distribute_forces(*on_circle([0, 180]), None, 0.5, -1, 10), "f_min"),
        (
            lambda: distribute_forces_batch(np.zeros((3, 2)), np.zeros((3, 2)), None, 0.5, 1, 10),
            "points",
        ),
        (lambda: preselect(np.zeros((2, 2, 2)), np.zeros((2, 3, 2)), 0.5), "normals"),
        (lambda: force_closure(*on_circle([0, 180]), [0.1, 0.2, 0.3]), "mu"),
        (lambda: two_contact_force_closure([0, 0, 0], [1, 0], [1, 0], [-1, 0], 0.5), "p1"),
        (lambda: ferrari_canny(*on_circle([0, 180]), 0.5, torque_scale=-1.0), "torque_scale"),
        (
            lambda: contact_loading(
                HertzWalton(G=1e6, nu=0.3, mu=0.5),
                *on_circle([0, 180]),
                [0.1],
                0.01,
                [1, 1],
                [0, 0],
            ),
            "rho",
        ),
        (
            lambda: contact_loading(
                HertzWalton(G=1e6, nu=0.3, mu=0.5),
                *on_circle([0, 180]),
                [0.1, 0.1],
                0.01,
                [1, 0],
                [0, 0],
            ),
            "f_n",
        ),
        (
            lambda: friction_limit(HertzWalton(G=1e6, nu=0.3, mu=0.5), pd_fraction=1.0),
            "pd_fraction",
        ),
    ],
)
def test_bad_input_raises_value_error_naming_the_argument(call, name):
    with pytest.raises(ValueError, match=name):
        call()


def test_effective_radius_used_by_contact_loading_is_r_on_flat_edges():
    law = HertzWalton(G=1e6, nu=0.3, mu=0.5)
    out = contact_loading(law, [[0.0, 0.05]], [[0.0, 1.0]], [np.inf], 0.02, [1.0], [0.0])
    np.testing.assert_allclose(out.R, [effective_radius(np.inf, 0.02)])
    np.testing.assert_allclose(out.c, [0.0], atol=0)
