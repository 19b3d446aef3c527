"""Tests of codesign.nlp: the co-design NLP and the gains-only NLP."""

from __future__ import annotations

from dataclasses import replace

import casadi as ca
import numpy as np
import pytest
from problems import whole_arm_ellipse
from scipy.optimize import brentq

import codesign.nlp._codesign as nlp_module
import gripper_topologies
from codesign.contact import HertzWalton
from codesign.errors import ModelError
from codesign.model import ContactGeometry, GraspModel, GraspPoint
from codesign.nlp import Combination, GainsNLP, GraspProblem, NLPOptions, build_nlp
from codesign.objects import Ellipse
from codesign.stability import criterion

GAIN_LO, GAIN_HI = [0, -1e4, 0, -100], [1e4, 1e4, 100, 100]


def _whole_arm():
    """The whole-arm paper's ellipse in the 2R whole-arm finger (factory in tests/problems.py)."""
    return whole_arm_ellipse()


@pytest.fixture(scope="module")
def whole_arm():
    return _whole_arm()


@pytest.fixture(scope="module")
def whole_arm_design(whole_arm):
    _, problem, comb = whole_arm
    return build_nlp(problem, NLPOptions(stability="criterion", omega0=900.0)).solve(comb)


def test_criterion_design_is_certified_and_stable_when_reevaluated_from_the_model(
    whole_arm, whole_arm_design
):
    model, problem, _ = whole_arm
    res = whole_arm_design
    assert res.success, res.message
    lin = model.linearize(res.point)
    crit = criterion(lin.D, lin.Kp, lin.Kd)
    assert crit.certified and np.max(np.linalg.eigvals(lin.A).real) < 0
    np.testing.assert_allclose(lin.residual, 0, atol=1e-6)
    state = model.contacts(res.point, res.point.q)
    assert np.all(state.f_n >= problem.f_min * (1 - 1e-6))
    assert np.all(np.abs(state.f_t) <= model.contact_law.mu * state.f_n)
    assert np.all(np.abs(res.tau_star) <= problem.torque_limits)
    # each pad stays on its link
    dims = dict(zip(model.topology.dimension_names, res.dims, strict=True))
    assert dims["pad1_along"] <= dims["link1_length"] + 1e-9
    assert dims["pad2_along"] <= dims["link2_length"] + 1e-9
    # the pads really sit on the contacts the combination asked for
    np.testing.assert_allclose(state.dn, res.dn, rtol=1e-9)


@pytest.mark.slow
def test_exact_mode_certifies_the_decay_rate_it_claims(whole_arm):
    model, problem, comb = whole_arm
    options = NLPOptions(stability="exact", objective="forces", omega0=900.0, sigma_min=5.0)
    res = build_nlp(problem, options).solve(comb)
    assert res.success, res.message
    assert model.linearize(res.point).decay_rate >= 5.0 * (1 - 1e-3)


def _margins(D, Kp, Kd):
    """Criterion margin with the exact skew norms and with the NLP's Frobenius bound.

    Written independently of codesign.stability: mass-normalise with D^-1/2 (scipy's
    sqrtm), ‖S‖₂ from the singular values, and the bound ‖S‖_F/√2 that the NLP
    encoding uses (exact for n ≤ 3, conservative above).
    """
    from scipy.linalg import sqrtm

    W = np.linalg.inv(np.real(sqrtm(D)))
    P, Q = W @ Kp @ W, W @ Kd @ W
    alpha = np.linalg.eigvalsh((P + P.T) / 2).min()
    beta = np.linalg.eigvalsh((Q + Q.T) / 2).min()
    Pa, Qa = (P - P.T) / 2, (Q - Q.T) / 2
    exact = np.linalg.norm(Pa, 2), np.linalg.norm(Qa, 2)
    frob = np.linalg.norm(Pa) / np.sqrt(2), np.linalg.norm(Qa) / np.sqrt(2)
    if alpha <= 0 or beta <= 0:
        return -np.inf, -np.inf
    return tuple(1 - (g**2 + beta * g * d) / (alpha * beta**2) for g, d in (exact, frob))


def test_least_symmetric_gain_equals_bisection_on_the_numeric_criterion(
    whole_arm_design, whole_arm
):
    model = whole_arm[0]
    point = whole_arm_design.point
    lin0 = model.linearize(replace(point, gains=np.zeros(4)))
    kpas, kds, kdas, m_min = 30.0, 40.0, 0.0, 0.2

    def margins(kps):
        kp_c, kd_c = model.controller.matrices([kps, kpas, kds, kdas], model.S)
        Kp, Kd = lin0.Kp.copy(), lin0.Kd.copy()
        Kp[3:, 3:] += kp_c
        Kd[3:, 3:] += kd_c
        return _margins(lin0.D, Kp, Kd)

    # the margin rises with kps here; bisection finds the least certifying kps
    assert max(margins(0.0)) < m_min < min(margins(1e4))
    k_exact = brentq(lambda k: margins(k)[0] - m_min, 0.0, 1e4, xtol=1e-10, rtol=1e-13)
    k_frob = brentq(lambda k: margins(k)[1] - m_min, 0.0, 1e4, xtol=1e-10, rtol=1e-13)
    # ω0 near √α keeps the encoding's strictness ε negligible (its effect grows as ω0²)
    gains_nlp = GainsNLP(model, GAIN_LO, GAIN_HI, "criterion", omega0=100.0,
                         objective="min_gains", margin_min=m_min,
                         ipopt=(("tol", 1e-12),))  # fmt: skip
    res = gains_nlp.solve(lin0.D, lin0.Kp, lin0.Kd, fixed_gains=[np.nan, kpas, kds, kdas])
    assert res.success, res.status
    # n = 5: the NLP's skew-norm bound is the Frobenius one, matched to 1e-6 ...
    np.testing.assert_allclose(res.gains[0], k_frob, rtol=1e-6)
    # ... which is conservative: it needs a little more gain than the exact criterion
    assert k_exact <= res.gains[0] <= 1.05 * k_exact


def _fixture_under_sideways_gravity():
    law = HertzWalton(G=0.5e6, nu=0.47, mu=0.8, b_n=100.0, b_t=100.0)
    r, a, b = 0.01, 0.06, 0.04
    model = GraspModel(gripper_topologies.load("fixture", k=2, pad_radius=r), law)
    shape = Ellipse(a, b)
    mass, outline = shape.mass_properties(950.0, 0.03), shape.sample(32)
    geometry = ContactGeometry(points=[[0, -b], [0, b]], normals=[[0, -1.0], [0, 1.0]],
                               curvature=[b / a**2] * 2)  # fmt: skip
    gravity = np.array([-9.81, 0.0])  # along the contacts' tangents: friction carries it
    comb = Combination(geometry, np.zeros(3), mass.mass, mass.inertia, outline.points,
                       outline.normals, np.full(2, 1e-3), np.zeros(2), gravity=gravity)  # fmt: skip
    problem = GraspProblem(model, f_min=1.0, f_max=50.0, gain_lower=np.zeros(0),
                           gain_upper=np.zeros(0), friction_margin=0.9)  # fmt: skip
    return law, r, a, b, model, geometry, mass, gravity, comb, problem


@pytest.mark.parametrize("margin_min", [0.5, 0.998])
def test_fixture_optimum_matches_a_brute_force_grid_search(margin_min):
    """min Σ|F|² over the one-parameter family of this grasp, by brute force.

    Moment balance forces f_t,1 = f_t,2 = m g / 2 and force balance f_n,1 = f_n,2,
    so the grasp is a one-parameter family in f_n. The grid walks f_n upward in
    0.01 N steps, maps it to (δn, c) by the inverse contact law, puts the pads there
    and keeps the first grasp within the slope bound and certified with margin ≥
    margin_min (the objective grows with f_n). The margin binds at 0.998; the
    friction margin binds at 0.5.
    """
    law, r, a, b, model, geometry, mass, gravity, comb, problem = _fixture_under_sideways_gravity()
    res = build_nlp(problem, NLPOptions(margin_min=margin_min, omega0=300.0)).solve(comb)
    assert res.success, res.message
    f_t = mass.mass * 9.81 / 2
    R = r / (1 + r * b / a**2)
    step = 0.01
    for f_n in np.arange(problem.f_min, problem.f_max, step):
        dn, c = law.penetration(R, f_n, f_t)
        if abs(c) > problem.slope_max:
            continue
        point = GraspPoint(q=np.zeros(3), dims=np.array([0, -(b + r - dn), 0, b + r - dn]),
                           gains=np.zeros(0), geometry=geometry, slopes=np.array([-c, c]),
                           mass=mass.mass, inertia=mass.inertia, gravity=gravity)  # fmt: skip
        lin = model.linearize(point)
        assert np.max(np.abs(lin.residual)) < 1e-6  # the family is in equilibrium
        if criterion(lin.D, lin.Kp, lin.Kd).margin >= margin_min:
            break
    np.testing.assert_allclose(res.f_n, f_n, atol=step)
    np.testing.assert_allclose(np.abs(res.f_t), f_t, rtol=1e-6)


def test_reverification_catches_a_wrong_nlp_expression(monkeypatch, whole_arm):
    """An NLP whose criterion sees a wrongly stiffened system claims a design that
    the model refutes: zero gains leave the finger unstable."""
    _, problem, comb = whole_arm
    original = nlp_module.criterion_constraints

    def wrong(D, Kp, Kd, *args, **kwargs):
        return original(D, Kp + 1e6 * ca.SX.eye(Kp.shape[0]), Kd + 1e3 * ca.SX.eye(Kp.shape[0]),
                        *args, **kwargs)  # fmt: skip

    monkeypatch.setattr(nlp_module, "criterion_constraints", wrong)
    nlp = build_nlp(problem, NLPOptions(stability="criterion", omega0=900.0))
    res = nlp.solve(comb, fixed_gains=[0.0, 0.0, 0.0, 0.0])
    assert not res.success
    assert res.status == "Verification_Failed"
    assert "not" in res.message and res.decay_rate < 0


def test_unreachable_cell_is_reported_not_raised(whole_arm):
    model, problem, comb = whole_arm
    topo = model.topology
    lower, upper = topo.dimension_lower.copy(), topo.dimension_upper.copy()
    for name in ("base_x", "base_y"):  # the finger's base stays at the origin
        lower[topo.dimension_index(name)] = upper[topo.dimension_index(name)] = 0.0
    far = replace(comb, pose=np.array([0.02, 2.5, 0.0]))  # beyond any link length bound
    res = build_nlp(problem, NLPOptions(omega0=900.0)).solve(far, lower, upper)
    assert not res.success
    assert res.status != "Solve_Succeeded" and res.message


def test_bad_problem_settings_raise_clear_errors(whole_arm):
    model = whole_arm[0]
    with pytest.raises(ModelError, match="gain bounds"):
        GraspProblem(model, 1.0, 50.0, gain_lower=[0, 0], gain_upper=[1, 1])
    with pytest.raises(ModelError, match="finite"):
        GraspProblem(model, 1.0, 50.0, gain_lower=GAIN_LO, gain_upper=[np.inf, 1, 1, 1])
    with pytest.raises(ModelError, match="friction_margin"):
        GraspProblem(model, 1.0, 50.0, GAIN_LO, GAIN_HI, friction_margin=1.5)
    with pytest.raises(ModelError, match="stability"):
        NLPOptions(stability="eigen")
    with pytest.raises(ModelError, match="omega0"):
        NLPOptions(omega0=-1.0)


@pytest.mark.slow
def test_exact_mode_fallback_after_a_failed_joint_solve_is_verified_by_eigenvalues(whole_arm):
    """The joint solve is made to fail; the staged fallback (geometry, then certified
    gains) must return a grasp whose eigenvalues decay at least at σ_min."""
    model, problem, comb = whole_arm
    sigma_min = 10.0
    nlp = build_nlp(problem, NLPOptions(stability="exact", omega0=900.0, sigma_min=sigma_min))
    joint_run = nlp._run

    def failing_run(inputs, *limits):
        x, _, _, iterations, elapsed, objective = joint_run(inputs, *limits)
        return x, False, "Maximum_Iterations_Exceeded", iterations, elapsed, objective

    nlp._run = failing_run  # only this NLP's joint solve; the fallback NLPs are separate
    res = nlp.solve(comb)
    assert res.success and res.status.endswith("(staged)"), (res.status, res.message)
    lin = model.linearize(res.point)
    assert np.max(np.linalg.eigvals(lin.A).real) <= -sigma_min * (1 - 1e-3)
    state = model.contacts(res.point, res.point.q)
    assert np.all(state.f_n >= problem.f_min * (1 - 1e-6))
    assert np.all(np.abs(state.f_t) <= model.contact_law.mu * state.f_n)
    assert np.all(np.abs(res.tau_star) <= problem.torque_limits)


def test_a_solve_without_its_pin_is_the_unpinned_nlps_solve_and_the_pin_changes_only_gains(
    whole_arm, whole_arm_design
):
    # the reference of pin=False is the NLP built with pin_gains=False (the option's
    # own path); pinned and unpinned must share the verdict, grasp and forces
    _, problem, comb = whole_arm
    options = NLPOptions(stability="criterion", omega0=900.0)
    unpinned = build_nlp(problem, options).solve(comb, pin=False)
    plain = build_nlp(problem, replace(options, pin_gains=False)).solve(comb)
    pinned = whole_arm_design
    assert unpinned.success and plain.success and pinned.success
    np.testing.assert_array_equal(unpinned.gains, plain.gains)
    assert unpinned.margin == plain.margin
    assert not np.array_equal(unpinned.gains, pinned.gains)  # the pin did something here
    for name in ("q_g", "dims", "dn", "slopes", "f_n", "f_t"):
        np.testing.assert_array_equal(getattr(unpinned, name), getattr(pinned, name), name)
    assert pinned.margin >= unpinned.margin - 1e-12  # the pin maximises the margin
