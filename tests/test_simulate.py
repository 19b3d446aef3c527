"""Tests of codesign.stability.Simulator: the nonlinear simulation agrees with the linearisation."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from problems import RUBBER, random_grasp, whole_arm_ellipse

import gripper_topologies
from codesign.contact import HertzWalton, LinearSpring
from codesign.errors import ModelError
from codesign.model import ContactGeometry, GraspModel, GraspPoint
from codesign.nlp import NLPOptions, build_nlp
from codesign.stability import MAX_STEPS, VERDICTS, Simulator, fit_exponential_rate
from codesign.stability._simulate import _sample_count


def _ellipse_in_fixture(law, a, b, r, delta, axis):
    """An ellipse squeezed between two stationary pads at the ends of one axis."""
    model = GraspModel(gripper_topologies.load("fixture", k=2, pad_radius=r), law)
    if axis == "minor":  # contacts at (0, ±b), radius of curvature a²/b
        geometry = ContactGeometry(points=[[0, -b], [0, b]], normals=[[0, -1.0], [0, 1.0]],
                                   curvature=[b / a**2] * 2)  # fmt: skip
        dims = np.array([0, -(b + r - delta), 0, b + r - delta])
    else:  # contacts at (±a, 0), radius of curvature b²/a
        geometry = ContactGeometry(points=[[-a, 0], [a, 0]], normals=[[-1.0, 0], [1.0, 0]],
                                   curvature=[a / b**2] * 2)  # fmt: skip
        dims = np.array([-(a + r - delta), 0, a + r - delta, 0])
    mass = 1200 * 0.02 * np.pi * a * b  # [kg], 2 cm thick, 1200 kg/m³
    point = GraspPoint(q=np.zeros(3), dims=dims, gains=np.zeros(0), geometry=geometry,
                       slopes=np.zeros(2), mass=mass, inertia=mass * (a**2 + b**2) / 4)  # fmt: skip
    return model, point


def _eigenvalues(model, point):
    """Eigenvalues of ``[[0, I], [−D⁻¹Kp, −D⁻¹Kd]]`` built here with numpy, slowest first."""
    lin = model.linearize(point)
    n = lin.D.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(lin.D, lin.Kp), -np.linalg.solve(lin.D, lin.Kd)]])  # fmt: skip
    lam = np.linalg.eigvals(A)
    return lam[np.argsort(-lam.real)]


@pytest.fixture(scope="module")
def demo_design():
    """The grasp ``make demo`` prints: the whole-arm paper's ellipse in the 2R whole-arm finger,
    designed by the co-design NLP in criterion mode (ω0 = 900 rad/s) as in
    :mod:`codesign.demo`."""
    model, problem, comb = whole_arm_ellipse()
    result = build_nlp(problem, NLPOptions(stability="criterion", omega0=900.0)).solve(comb)
    assert result.success, result.message
    return model, result.point


def test_exponential_fit_recovers_a_known_rate():
    t = np.linspace(0, 2, 4001)
    y = 3.0 * np.exp(-1.7 * t) * np.abs(np.cos(40 * t) + 0.1)
    assert abs(fit_exponential_rate(t, y, period=2 * np.pi / 40) - 1.7) < 0.02
    assert abs(fit_exponential_rate(t, np.exp(0.8 * t)) + 0.8) < 1e-9


@pytest.mark.slow
def test_stable_grasp_decays_at_the_rate_of_its_eigenvalues():
    law = HertzWalton(G=0.5e6, nu=0.47, mu=0.8, b_n=5.0, b_t=5.0)
    model, point = _ellipse_in_fixture(law, 0.06, 0.04, 0.01, 5e-4, "minor")
    sigma = model.linearize(point).decay_rate
    assert sigma > 0
    result = Simulator(model).run(point, perturbation=0.01)
    assert result.success
    assert result.verdict == "decays"
    assert abs(result.rate - sigma) <= 0.05 * sigma
    assert result.rate == pytest.approx(result.predicted_rate, rel=0.05)


@pytest.mark.slow
def test_snapping_grasp_with_an_unstable_eigenvalue_grows():
    # squeezed along the major axis beyond the coin-snapping preload (see test_model)
    law = LinearSpring(k_n=2e4, k_t=1e3, mu=0.8, b_n=2.0, b_t=2.0)
    model, point = _ellipse_in_fixture(law, 0.06, 0.04, 0.03, 3.5e-3, "major")
    sigma = model.linearize(point).decay_rate
    assert sigma < 0
    result = Simulator(model).run(point, perturbation=0.01)
    assert result.verdict == "grows"
    assert abs(result.rate - sigma) <= 0.05 * abs(sigma)


@pytest.mark.slow
def test_large_pull_reports_contact_lost_and_a_loaded_tangent_reports_slip():
    law = HertzWalton(G=0.5e6, nu=0.47, mu=0.8, b_n=5.0, b_t=5.0)
    model, point = _ellipse_in_fixture(law, 0.06, 0.04, 0.01, 5e-4, "minor")
    sim = Simulator(model)
    # push the object 1.5 overlaps sideways along y: one contact must open
    lost = sim.run(point, perturbation=1.5, direction=[0.0, 1.0, 0.0], t_end=0.02)
    assert lost.verdict == "contact lost" and lost.contact_lost
    # tangential load at 98 % of the friction bound, then a tangential kick
    bound = law.slope_bound()
    loaded = replace(point, slopes=np.array([0.98, -0.98]) * bound)
    loaded = replace(loaded, wrench=-model.equilibrium(loaded).object_residual)
    slip = sim.run(loaded, perturbation=0.2, direction=[1.0, 0.0, 0.0], t_end=0.005)
    assert slip.verdict == "slipped" and slip.slipped


def test_simulation_rejects_a_bad_direction():
    law = HertzWalton(G=0.5e6, nu=0.47, mu=0.8, b_n=5.0, b_t=5.0)
    model, point = _ellipse_in_fixture(law, 0.06, 0.04, 0.01, 5e-4, "minor")
    sim = Simulator(model)
    with pytest.raises(ModelError, match="direction"):
        sim.run(point, direction="sideways")
    with pytest.raises(ModelError, match="direction"):
        sim.run(point, direction=[1.0, 0.0])


@pytest.mark.slow
def test_fitted_rate_matches_slowest_eigenvalue_on_the_demo_design(demo_design):
    model, point = demo_design
    lam = _eigenvalues(model, point)[0]
    sigma = -lam.real
    assert sigma > 0 and lam.imag != 0  # a decaying oscillation: the case the fit got wrong
    result = Simulator(model).run(point, perturbation=0.01)
    assert result.success
    assert result.verdict == "decays"
    assert abs(result.rate - sigma) <= 0.05 * sigma
    # the run covers several periods of the slowest mode, not ~1.25 of them
    assert result.t[-1] >= 3 * 2 * np.pi / abs(lam.imag) * (1 - 1e-9)


@pytest.mark.slow
def test_nonlinear_demo_trajectory_follows_the_linearised_system_from_the_same_start(
    demo_design,
):
    # the simulator's own dynamics, checked against Δz(t) = expm(A t) Δz(0) built here
    from scipy.linalg import expm

    model, point = demo_design
    result = Simulator(model).run(point, perturbation=0.01, samples=200)
    lin = model.linearize(point)
    n = lin.D.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(lin.D, lin.Kp), -np.linalg.solve(lin.D, lin.Kd)]])  # fmt: skip
    z0 = np.concatenate([result.q[0] - point.q, result.qd[0]])
    linear = np.array([expm(A * t) @ z0 for t in result.t])[:, :n]
    deviation = result.q - point.q
    scale = np.max(np.abs(deviation), axis=0)
    assert np.max(np.abs(deviation - linear) / scale) < 5e-3  # measured 5e-4


def _disc_between_linear_springs(b_n=2.0, b_t=40.0):
    """A disc of radius 40 mm squeezed 1 mm between two pads of linear springs along y.

    Moving along the contact normal y changes both overlaps by ∓y exactly, so that
    motion is the linear oscillator ``m y'' + 2 b_n y' + 2 k_n y = 0`` (decay rate
    ``b_n / m``), and a sideways x motion is ``m x'' + 2 b_t x' + κ x = 0`` (rate
    ``b_t / m``) — ``κ`` holds the preload's geometric terms, but not the damping.
    """
    law = LinearSpring(k_n=2e4, k_t=2e4, mu=0.8, b_n=b_n, b_t=b_t)
    return _ellipse_in_fixture(law, 0.04, 0.04, 0.01, 1e-3, "minor")


def _disc_rates(point, b_n=2.0, k_n=2e4):
    """Closed form of the disc's normal motion: decay rate σ [1/s], frequency ω [rad/s]."""
    sigma = b_n / point.mass
    return sigma, np.sqrt(2 * k_n / point.mass - sigma**2)


def test_default_horizon_spans_three_slowest_time_constants():
    model, point = _disc_between_linear_springs(b_n=2.0, b_t=40.0)
    sigma, omega = _disc_rates(point)
    assert 3 / sigma > 3 * 2 * np.pi / omega  # the time constants, not the periods, decide
    result = Simulator(model).run(point)
    assert result.horizon_needed == pytest.approx(3 / sigma, rel=1e-6)
    assert result.t[-1] == pytest.approx(3 / sigma, rel=1e-6)
    assert result.verdict == "decays" and result.reason == ""
    assert result.rate == pytest.approx(sigma, rel=0.05)


def test_default_horizon_spans_three_periods_of_a_strongly_damped_slowest_mode():
    model, point = _disc_between_linear_springs(b_n=20.0, b_t=40.0)
    sigma, omega = _disc_rates(point, b_n=20.0)
    assert 3 * 2 * np.pi / omega > 3 / sigma  # here the periods decide
    result = Simulator(model).run(point)
    assert result.horizon_needed == pytest.approx(3 * 2 * np.pi / omega, rel=1e-6)
    assert result.t[-1] == pytest.approx(result.horizon_needed, rel=1e-9)
    assert result.verdict == "decays"


def test_simulation_cut_short_by_cost_limit_is_inconclusive():
    model, point = _disc_between_linear_springs(b_n=2.0, b_t=40.0)
    sigma, _ = _disc_rates(point)
    sim = Simulator(model)
    full = sim.run(point)
    result = sim.run(point, max_steps=100)
    assert 0 < result.t[-1] < 0.5 * full.t[-1]  # stopped before the budget ran out
    assert result.success  # the integrator did its part: the horizon is what is missing
    assert result.verdict == "inconclusive" and full.verdict == "decays"
    assert "needed" in result.reason and "max_steps" in result.reason
    assert f"{3 / sigma:.4g} s needed" in result.reason
    # the samples it kept are those of the full run: the same grid, cut
    np.testing.assert_allclose(result.q, full.q[: result.t.size], rtol=0, atol=1e-12)


def test_a_t_end_shorter_than_the_needed_horizon_is_inconclusive_and_a_longer_one_decays():
    model, point = _disc_between_linear_springs(b_n=2.0, b_t=40.0)
    sigma, _ = _disc_rates(point)
    sim = Simulator(model)
    short = sim.run(point, t_end=0.5 / sigma)
    assert short.t[-1] == pytest.approx(0.5 / sigma, rel=1e-12)
    assert short.verdict == "inconclusive" and "t_end" in short.reason
    longer = sim.run(point, t_end=4 / sigma, max_steps=1)  # a given t_end is not capped
    assert longer.t[-1] == pytest.approx(4 / sigma, rel=1e-12)
    assert longer.verdict == "decays"


def test_the_compiled_integrators_agree_with_lsoda_on_the_closed_form_rate():
    model, point = _disc_between_linear_springs(b_n=2.0, b_t=40.0)
    sigma, _ = _disc_rates(point)
    sim = Simulator(model)
    rates = {m: sim.run(point, method=m, samples=400).rate for m in ("adams", "bdf", "lsoda")}
    for method, rate in rates.items():
        assert rate == pytest.approx(sigma, rel=0.02), method


def test_inconclusive_is_a_verdict_and_max_steps_defaults_to_the_documented_limit():
    import inspect

    assert "inconclusive" in VERDICTS
    assert inspect.signature(Simulator.run).parameters["max_steps"].default == MAX_STEPS


def test_unresolved_samples_step_through_the_phase_of_the_oscillation():
    omega = 2 * np.pi * 1000.0  # [rad/s]: 1 kHz, sampled every ~10 periods
    count = _sample_count(10.0, 1001, omega)
    assert 1001 <= count <= 1101
    phase = (10.0 / (count - 1) * 1000.0) % 1  # periods per sample step, fractional part
    assert 0.55 < phase < 0.7  # not 0: the samples would all see one phase
    assert _sample_count(10.0, 1001, 2 * np.pi * 10.0) == 1001  # resolved: unchanged


@pytest.mark.slow
def test_fitted_rate_is_the_closed_form_rate_of_a_disc_between_linear_springs():
    model, point = _disc_between_linear_springs(b_n=2.0, b_t=40.0)
    m, k_n, b_n = point.mass, 2e4, 2.0
    sigma = b_n / m  # [1/s], the least-damped motion (sideways: b_t/m is 20 x faster)
    omega = np.sqrt(2 * k_n / m - sigma**2)  # [rad/s]
    result = Simulator(model).run(point, perturbation=0.01)
    assert result.verdict == "decays"
    assert abs(result.rate - sigma) <= 0.05 * sigma
    assert result.fitted_eigenvalue.imag == pytest.approx(omega, rel=1e-3)
    # the fitted envelope is the closed-form exp(−σ t), without the oscillation
    np.testing.assert_allclose(result.envelope, np.exp(-sigma * result.t), rtol=1e-3)


@pytest.mark.slow
def test_a_sideways_push_is_fitted_to_the_tangential_mode_it_excites():
    model, point = _disc_between_linear_springs(b_n=2.0, b_t=40.0)
    sigma_t = 40.0 / point.mass  # [1/s]: the sideways push leaves the normal mode at rest
    result = Simulator(model).run(point, perturbation=0.01, direction=[1.0, 0.0, 0.0])
    assert result.verdict == "decays"
    assert abs(result.rate - sigma_t) <= 0.05 * sigma_t
    assert result.predicted_rate == pytest.approx(2.0 / point.mass, rel=1e-6)


@pytest.mark.slow
def test_growing_oscillation_of_the_demo_design_with_negative_joint_damping_grows(
    demo_design,
):
    model, point = demo_design
    gains = point.gains.copy()
    gains[model.controller.gain_names.index("kds")] = -10.0  # [N·m·s/rad]: pumps energy in
    unstable = replace(point, gains=gains)
    lam = _eigenvalues(model, unstable)[0]
    assert lam.real > 0 and lam.imag != 0  # flutter, not divergence
    # 0.1 %: the growth by e³ over the run stays inside the friction cones
    result = Simulator(model).run(unstable, perturbation=1e-3)
    assert result.verdict == "grows"
    assert abs(result.rate + lam.real) <= 0.05 * lam.real


@pytest.mark.slow
@pytest.mark.parametrize("name", gripper_topologies.available())
def test_fitted_rate_matches_the_eigenvalues_on_every_topology(name):
    model = GraspModel(gripper_topologies.load(name), RUBBER, "scalar")
    point = random_grasp(model, np.random.default_rng(1))
    sigma = -_eigenvalues(model, point)[0].real
    assert sigma > 0
    result = Simulator(model).run(point, perturbation=0.01)
    assert result.verdict == "decays"
    assert abs(result.rate - sigma) <= 0.05 * sigma


def test_simulation_rejects_bad_options():
    model, point = _disc_between_linear_springs()
    sim = Simulator(model)
    for options, word in [({"perturbation": 0.0}, "perturbation"),
                          ({"perturbation": np.nan}, "perturbation"),
                          ({"t_end": -1.0}, "t_end"), ({"samples": 3}, "samples"),
                          ({"max_steps": 0}, "max_steps"), ({"n_periods": -1.0}, "n_periods"),
                          ({"max_time": 0.0}, "max_time"), ({"method": "euler"}, "method"),
                          ({"direction": [np.nan, 0.0, 0.0]}, "direction"),
                          ({"direction": [0.0, 0.0, 0.0]}, "direction")]:  # fmt: skip
        with pytest.raises(ModelError, match=word):
            sim.run(point, **options)


def test_simulation_rejects_an_equilibrium_with_an_open_contact():
    law = LinearSpring(k_n=2e4, k_t=2e4, mu=0.8, b_n=2.0, b_t=40.0)
    model, point = _ellipse_in_fixture(law, 0.04, 0.04, 0.01, -1e-4, "minor")  # pads apart
    with pytest.raises(ModelError, match="closed"):
        Simulator(model).run(point)


def test_exponential_fit_rejects_mismatched_samples():
    with pytest.raises(ModelError, match="length"):
        fit_exponential_rate(np.linspace(0, 1, 5), np.ones(4))
