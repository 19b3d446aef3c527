"""Tests of codesign.model: the grasp's generalised force and its linearisation."""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np
import pytest
from problems import RUBBER, SPRINGS, all_models, random_grasp
from scipy.optimize import brentq

import gripper_topologies
from codesign.contact import HertzWalton, LinearSpring
from codesign.errors import ModelError
from codesign.model import ContactGeometry, Controller, GraspModel, GraspPoint

MODELS = all_models()


def _skew_norm(K):
    return np.linalg.norm(K - K.T) / 2


def _fd_jacobians(model, point, rel_step=1e-3):
    """Central finite differences of Q in q and q' at the equilibrium."""
    n = model.n
    # steps: a fraction of the smallest overlap for positions, an arbitrary rate for velocities
    h = rel_step * np.min(model.contacts(point, point.q).dn)
    Kp = np.empty((n, n))
    Kd = np.empty((n, n))
    zero = np.zeros(n)
    for j in range(n):
        e = np.zeros(n)
        e[j] = 1.0
        Kp[:, j] = -(
            model.force(point, point.q + h * e, zero) - model.force(point, point.q - h * e, zero)
        ) / (2 * h)
        Kd[:, j] = (
            -(model.force(point, point.q, 1e-3 * e) - model.force(point, point.q, -1e-3 * e)) / 2e-3
        )
    return Kp, Kd


@pytest.mark.parametrize("name", sorted(MODELS))
def test_kp_and_kd_equal_central_finite_differences_for_every_topology(name):
    model = MODELS[name]
    rng = np.random.default_rng(7)
    for _ in range(3):
        point = random_grasp(model, rng)
        lin = model.linearize(point)
        np.testing.assert_allclose(lin.residual, 0, atol=1e-9)  # it is an equilibrium
        Kp_fd, Kd_fd = _fd_jacobians(model, point)
        assert np.max(np.abs(lin.Kp - Kp_fd)) <= 1e-6 * np.max(np.abs(lin.Kp))
        assert np.max(np.abs(lin.Kd - Kd_fd)) <= 1e-6 * np.max(np.abs(lin.Kd))


@pytest.mark.parametrize("structure", ["scalar", "diagonal", "full"])
def test_controller_gains_enter_kp_and_kd_as_minus_the_pd_matrices(structure):
    topo = gripper_topologies.load("whole_arm_2r")
    model = GraspModel(topo, RUBBER, structure)
    rng = np.random.default_rng(3)
    point = random_grasp(model, rng)
    zero = replace(point, gains=np.zeros(model.controller.n_gains))
    kp_c, kd_c = model.controller.matrices(point.gains, topo.S)
    lin, lin0 = model.linearize(point), model.linearize(zero)
    np.testing.assert_allclose(lin.Kp[3:, 3:] - lin0.Kp[3:, 3:], kp_c, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(lin.Kd[3:, 3:] - lin0.Kd[3:, 3:], kd_c, rtol=1e-12, atol=1e-9)
    if structure == "scalar":
        g = point.gains
        np.testing.assert_allclose(kp_c, g[0] * np.eye(2) + g[1] * np.array([[0, -1], [1, 0]]))


def test_full_controller_reproduces_any_matrix():
    ctrl = Controller("full", 3)
    rng = np.random.default_rng(0)
    gains = rng.standard_normal(ctrl.n_gains)
    kp, kd = ctrl.matrices(gains, np.zeros((3, 3)))
    sym = (kp + kp.T) / 2
    iu = np.triu_indices(3)
    np.testing.assert_allclose(sym[iu], gains[:6])
    np.testing.assert_allclose(((kp - kp.T) / 2)[np.triu_indices(3, 1)], gains[6:9])
    np.testing.assert_allclose(((kd + kd.T) / 2)[iu], gains[9:15])


def _rectangle_fixture(law, w=0.04, r=0.01, delta=(6e-4, 9e-4)):
    """Two pads on the flat faces x = ±w of a rectangle, object at the origin."""
    topo = gripper_topologies.load("fixture", k=2, pad_radius=r)
    model = GraspModel(topo, law)
    # pad 1 at −x, pad 2 at +x, each overlapping its face by delta_i
    dims = np.array([-(w + r - delta[0]), 0.0, w + r - delta[1], 0.0])
    geometry = ContactGeometry(
        points=[[-w, 0.0], [w, 0.0]], normals=[[-1.0, 0.0], [1.0, 0.0]], curvature=[0.0, 0.0]
    )
    point = GraspPoint(
        q=np.zeros(3), dims=dims, gains=np.zeros(0), geometry=geometry, slopes=np.zeros(2),
        mass=0.5, inertia=1e-3,
    )  # fmt: skip
    return model, replace(point, wrench=-model.equilibrium(point).object_residual)


def test_rectangle_between_flat_faces_matches_hand_computed_stiffness():
    """Closed form worked by hand (normal preload only, c = 0).

    Contact i on face x = ±w with overlap δ_i: translation x changes δn_i to first
    order (stiffness ∂f_n/∂δn = 3/2 k_n √δ), translation y slides along the flat
    face (tangential stiffness k_t √δ, δn unchanged), so the translational block is
    diag(Σ ∂f_n/∂δn, Σ ∂f_t/∂δt): the sum of the contact stiffnesses. Rotation by θ
    moves the object's material point (±w, 0) tangentially by wθ (elastic term
    k_t √δ w²) and changes the overlap to second order,
    δn(θ) = r + w − (w + r − δ) cos θ, so the preload contributes f_n (w + r − δ):
    seed 002's preload term of the α > 0 test (P22 − P12ᵀP11⁻¹P12 + preload).
    """
    w, r, delta = 0.04, 0.01, (6e-4, 9e-4)
    law = HertzWalton(G=0.5e6, nu=0.47, mu=0.8)
    model, point = _rectangle_fixture(law, w, r, delta)
    Kp = model.linearize(point).Kp
    k_nn = [law.stiffness(r, d, 0.0)[1, 1] for d in delta]
    k_tt = [law.stiffness(r, d, 0.0)[0, 0] for d in delta]
    f_n = [law.normal_force(r, d) for d in delta]
    # translational block: the sum of the contact stiffnesses
    np.testing.assert_allclose(Kp[:2, :2], np.diag([sum(k_nn), sum(k_tt)]), rtol=1e-10)
    # rotation: elastic part P22 (tangential springs at arm w) plus the preload term
    P22 = sum(kt * w**2 for kt in k_tt)
    preload = sum(f * (w + r - d) for f, d in zip(f_n, delta, strict=True))
    np.testing.assert_allclose(Kp[2, 2], P22 + preload, rtol=1e-10)
    # y–θ coupling: unequal tangential springs at ±w, and unequal preloads through
    # ∂²δn/∂y∂θ = ±1 on the faces x = ±w; no x–θ coupling
    coupling = w * (k_tt[1] - k_tt[0]) + (f_n[1] - f_n[0])
    np.testing.assert_allclose(Kp[1, 2], coupling, rtol=1e-9)
    np.testing.assert_allclose(Kp[2, 1], coupling, rtol=1e-9)
    np.testing.assert_allclose(Kp[0, 2], 0, atol=1e-9 * P22)
    # α > 0 test: the rotational stiffness about the centre of compliance
    P = np.array([[sum(k_nn), 0, 0], [0, sum(k_tt), coupling], [0, coupling, P22 + preload]])
    schur = P[2, 2] - P[:2, 2] @ np.linalg.solve(P[:2, :2], P[:2, 2])
    ks = (Kp + Kp.T) / 2
    np.testing.assert_allclose(
        ks[2, 2] - ks[:2, 2] @ np.linalg.solve(ks[:2, :2], ks[:2, 2]), schur, rtol=1e-9
    )


@pytest.mark.parametrize("law", [SPRINGS, RUBBER], ids=["linear-springs", "hertz-walton"])
@pytest.mark.parametrize("name", ["fixture", "whole_arm_2r", "two_finger_2r"])
def test_normal_preload_only_gives_a_symmetric_stiffness(name, law):
    model = GraspModel(gripper_topologies.load(name), law)
    rng = np.random.default_rng(11)
    point = random_grasp(model, rng, slopes=np.zeros(model.k))
    if model.controller.n_gains:
        point = replace(point, gains=np.array([40.0, 0.0, 2.0, 0.0]))  # no skew gains
    Kp = model.linearize(point).Kp
    assert _skew_norm(Kp) <= 1e-9 * np.linalg.norm(Kp)


def test_walton_slope_makes_stiffness_asymmetric_and_skew_grows_with_slope():
    model = MODELS["fixture"]
    rng = np.random.default_rng(5)
    base = random_grasp(model, rng, slopes=np.zeros(2))
    skews = []
    for c in (0.0, 0.1, 0.2, 0.4, 0.8):
        point = replace(base, slopes=np.array([c, -0.5 * c]))
        point = replace(
            point, wrench=-model.equilibrium(replace(point, wrench=np.zeros(3))).object_residual
        )
        Kp = model.linearize(point).Kp
        skews.append(_skew_norm(Kp) / np.linalg.norm(Kp))
    assert skews[0] < 1e-12
    assert all(b > a for a, b in itertools.pairwise(skews))
    assert skews[-1] > 1e-3


def test_coin_snapping_makes_kp_indefinite_at_the_predicted_preload():
    """Seed 002: a preload beyond a threshold destabilises a compliant grasp.

    An ellipse (semi-axes a > b) is squeezed along its major axis between two
    stationary round pads of radius r with linear springs (k_n, k_t), c = 0, no
    gravity. Worked by hand from the overlap's second-order expansion
    (ρ = b²/a, d = ρ + r − δ, L = a + r − δ, preload f = k_n δ per contact):

        Kp_yy = 2 k_t − 2 f / d,      Kp_θθ = 2 k_t a² − 2 f L (a − ρ) / d,

    and Kp_xx = 2 k_n with no coupling, so by the α > 0 test (Schur complement
    about the centre of compliance, here the object's centre) (Kp)_s stops being
    positive definite at the smallest δ where one of these vanishes.
    """
    a, b, r = 0.06, 0.04, 0.03
    k_n, k_t = 2e4, 1e3
    law = LinearSpring(k_n=k_n, k_t=k_t, mu=0.8)
    rho = b**2 / a
    topo = gripper_topologies.load("fixture", k=2, pad_radius=r)
    model = GraspModel(topo, law)
    geometry = ContactGeometry(
        points=[[-a, 0.0], [a, 0.0]], normals=[[-1.0, 0.0], [1.0, 0.0]], curvature=[1 / rho] * 2
    )

    def lam_min(delta):
        dims = np.array([-(a + r - delta), 0.0, a + r - delta, 0.0])
        point = GraspPoint(q=np.zeros(3), dims=dims, gains=np.zeros(0), geometry=geometry,
                           slopes=np.zeros(2), mass=0.2, inertia=2e-4)  # fmt: skip
        Kp = model.linearize(point).Kp
        return np.linalg.eigvalsh((Kp + Kp.T) / 2).min() / np.abs(Kp).max()

    def yy(delta):
        return 2 * k_t - 2 * k_n * delta / (rho + r - delta)

    def tt(delta):
        return 2 * k_t * a**2 - 2 * k_n * delta * (a + r - delta) * (a - rho) / (rho + r - delta)

    hi = 0.5 * rho
    predicted = min(brentq(yy, 1e-9, hi), brentq(tt, 1e-9, hi))
    assert lam_min(0.98 * predicted) > 0
    assert lam_min(1.02 * predicted) < 0
    found = brentq(lam_min, 0.5 * predicted, 1.5 * predicted, xtol=1e-14)
    np.testing.assert_allclose(found, predicted, rtol=1e-6)


def test_mass_matrix_is_object_block_then_gripper_mass_matrix():
    model = MODELS["whole_arm_2r"]
    rng = np.random.default_rng(2)
    point = random_grasp(model, rng)
    D = model.linearize(point).D
    D_g = np.array(model.kinematics.mass_matrix(q_g=point.q[3:], dims=point.dims)["D_g"])
    np.testing.assert_allclose(D[:3, :3], np.diag([point.mass, point.mass, point.inertia]))
    np.testing.assert_allclose(D[3:, 3:], D_g)
    np.testing.assert_allclose(D[:3, 3:], 0)


def test_state_matrix_matches_the_second_order_system():
    model = MODELS["two_finger_2r"]
    point = random_grasp(model, np.random.default_rng(4))
    lin = model.linearize(point)
    n = model.n
    Dinv = np.linalg.inv(lin.D)
    np.testing.assert_allclose(lin.A[:n, n:], np.eye(n))
    np.testing.assert_allclose(lin.A[n:, :n], -Dinv @ lin.Kp, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(lin.A[n:, n:], -Dinv @ lin.Kd, rtol=1e-9, atol=1e-9)
    from codesign.stability import criterion

    crit = criterion(lin.D, lin.Kp, lin.Kd)
    if crit.certified:
        assert lin.decay_rate > 0


def test_walton_displacement_equals_slope_times_overlap_at_the_equilibrium():
    model = MODELS["whole_arm_3r"]
    point = random_grasp(model, np.random.default_rng(9))
    state = model.contacts(point, point.q)
    np.testing.assert_allclose(state.dt, point.slopes * state.dn, rtol=1e-12)
    law = model.contact_law
    np.testing.assert_allclose(
        np.abs(state.f_t / state.f_n), np.abs(law.force_ratio(point.slopes)), rtol=1e-10
    )


def test_moving_the_object_along_the_tangent_lowers_the_tangential_displacement():
    model = MODELS["fixture"]
    point = random_grasp(model, np.random.default_rng(1), gravity=(0, 0))
    state = model.contacts(point, point.q)
    for i in range(model.k):
        q = point.q.copy()
        q[:2] += 1e-7 * state.tangents[i]
        assert model.contacts(point, q).dt[i] < state.dt[i]


def test_bad_inputs_raise_clear_errors():
    model = MODELS["whole_arm_2r"]
    point = random_grasp(model, np.random.default_rng(0))
    with pytest.raises(ModelError, match="gains"):
        model.linearize(replace(point, gains=np.ones(3)))
    with pytest.raises(ModelError, match="mass"):
        replace(point, mass=-1.0)
    with pytest.raises(ModelError, match="structure"):
        GraspModel(model.topology, RUBBER, "bogus")
    with pytest.raises(ModelError, match="contact_law"):
        GraspModel(model.topology, "rubber")
    with pytest.raises(ModelError, match="unit"):
        ContactGeometry(points=[[0, 0]], normals=[[2.0, 0]], curvature=[0.0])
    with pytest.raises(ModelError, match="curvature"):
        ContactGeometry(points=[[0, 0]], normals=[[1.0, 0]], curvature=[-1.0])
