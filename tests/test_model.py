"""Tests of codesign.model: the grasp's generalised force and its linearisation.

Every expected value here is independent of the model: a closed form worked by
hand from the theory pages (docs/theory/) (with the contact constants ``k_n = 8G√R/(3(1−ν))`` and
``k_t = 16G√R/(3(2−ν))`` computed here, not taken from ``codesign.contact``), the
plain numpy reference of ``tests/reference.py``, or a physical law that must hold
for any grasp (hypothesis draws the grasps).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from problems import RUBBER, SPRINGS, all_models
from reference import Reference, random_equilibrium, rel_error
from scipy.optimize import brentq

import gripper_topologies
from codesign.contact import HertzWalton, LinearSpring
from codesign.errors import ModelError
from codesign.model import ContactGeometry, Controller, GraspModel, GraspPoint

MODELS = all_models()
SPRING_MODELS = all_models(SPRINGS)
TOPOLOGIES = sorted(MODELS)
J = np.array([[0.0, -1.0], [1.0, 0.0]])  # Ĵ
PROPERTY = settings(max_examples=25, deadline=None, derandomize=True)


def _sym(K):
    return (K + K.T) / 2


def _skew(K):
    return (K - K.T) / 2


def _hertz_walton_constants(G, nu, R):
    """``(k_n, k_t)`` of docs/theory/contact.rst [N/m^1.5], elastic-on-rigid pairing."""
    return 8 * G * math.sqrt(R) / (3 * (1 - nu)), 16 * G * math.sqrt(R) / (3 * (2 - nu))


def grasp_point(p) -> GraspPoint:
    """The model's grasp point with the fields of a reference point."""
    g = p.geometry
    return GraspPoint(q=p.q, dims=p.dims, gains=p.gains, slopes=p.slopes, mass=p.mass,
                      inertia=p.inertia, tau_star=p.tau_star, wrench=p.wrench, gravity=p.gravity,
                      geometry=ContactGeometry(g.points, g.normals, g.curvature))  # fmt: skip


def _reference_grasp(name, seed, law="rubber", **kwargs):
    models = MODELS if law == "rubber" else SPRING_MODELS
    model = models[name]
    ref = Reference(model.topology, model.contact_law)
    return model, ref, random_equilibrium(ref, np.random.default_rng(seed), **kwargs)


# ---------------------------------------------------------------------------
# closed forms: a rectangle between two flat faces
# ---------------------------------------------------------------------------

G, NU, W, R_PAD, MASS, INERTIA = 0.5e6, 0.47, 0.04, 0.01, 0.5, 1e-3
B_N, B_T = 30.0, 7.0  # [N·s/m]


def _rectangle(delta, slopes=(0.0, 0.0), gravity=(0.0, 0.0)):
    """Pads of radius r on the faces x = ±w of a rectangle at the origin, overlaps δ_i."""
    law = HertzWalton(G=G, nu=NU, mu=0.8, b_n=B_N, b_t=B_T)
    model = GraspModel(gripper_topologies.load("fixture", k=2, pad_radius=R_PAD), law)
    dims = np.array([-(W + R_PAD - delta[0]), 0.0, W + R_PAD - delta[1], 0.0])
    geometry = ContactGeometry(
        points=[[-W, 0.0], [W, 0.0]], normals=[[-1.0, 0.0], [1.0, 0.0]], curvature=[0.0, 0.0]
    )
    point = GraspPoint(q=np.zeros(3), dims=dims, gains=np.zeros(0), geometry=geometry,
                       slopes=np.asarray(slopes, dtype=float), mass=MASS, inertia=INERTIA,
                       gravity=np.asarray(gravity, dtype=float))  # fmt: skip
    return model, point


def _rectangle_closed_form(delta, slopes):
    """Kp, Kd and the unbalanced residual of :func:`_rectangle`, worked by hand.

    Contact i (pad 1 on the left face, pad 2 on the right) has, at q* = 0,
    ``∇δn_1 = (−1, 0, 0)``, ``∇δn_2 = (1, 0, 0)``, ``∇δt_1 = (0, −1, w)``,
    ``∇δt_2 = (0, 1, w)`` (material points at the faces), Hessians of the overlap
    ``∂²δn_i/∂θ² = L_i = w + r − δ_i`` and ``∂²δn_i/∂y∂θ = ∓1``, and the moment arm
    of the tangential force about the centre stays ``−w`` while its direction turns
    with θ: ``∂(Gᵀt_i)/∂θ = (∓1, 0, 0)``. With ``k_nn = 3/2 k_n √δ``,
    ``k_tt = k_t √δ``, ``k_tn = ½ k_t c √δ`` (∂f_t/∂δn on the loading path),
    ``f_n = k_n δ^{3/2}``, ``f_t = k_t c δ^{3/2}``::

        Kp = Σ k_nn a aᵀ + f_n ∇²δn + k_tt b bᵀ + k_tn b aᵀ − f_t ∂(Gᵀt)/∂q
        Kd = Σ b_n a aᵀ + b_t b bᵀ = diag(2 b_n, 2 b_t, 2 b_t w²)

    and the residual (no wrench) is ``(f_n1 − f_n2, f_t1 − f_t2 + m g_y, −w (f_t1 + f_t2))``.
    """
    k_n, k_t = _hertz_walton_constants(G, NU, R_PAD)  # flat face: R = r
    Kp, Kd = np.zeros((3, 3)), np.zeros((3, 3))
    residual = np.zeros(3)
    for i, (d, c) in enumerate(zip(delta, slopes, strict=True)):
        sign = -1.0 if i == 0 else 1.0
        a = np.array([sign, 0.0, 0.0])
        b = np.array([0.0, sign, W])
        Hn = np.zeros((3, 3))
        Hn[2, 2] = W + R_PAD - d
        Hn[1, 2] = Hn[2, 1] = sign
        Ht = np.zeros((3, 3))
        Ht[0, 2] = sign
        f_n, f_t = k_n * d**1.5, k_t * c * d**1.5
        k_nn, k_tt, k_tn = 1.5 * k_n * d**0.5, k_t * d**0.5, 0.5 * k_t * c * d**0.5
        Kp += k_nn * np.outer(a, a) + f_n * Hn + k_tt * np.outer(b, b) + k_tn * np.outer(b, a)
        Kp -= f_t * Ht
        Kd += B_N * np.outer(a, a) + B_T * np.outer(b, b)
        residual += np.array([-sign * f_n, -sign * f_t, -W * f_t])
    return Kp, Kd, residual


@pytest.mark.parametrize("slopes", [(0.0, 0.0), (0.3, -0.1), (-0.2, -0.25)])
def test_rectangle_between_flat_faces_has_the_hand_computed_stiffness_and_damping(slopes):
    """Hertz normal, Walton tangential (and its δn coupling), preload and damping terms."""
    delta = (6e-4, 9e-4)
    model, point = _rectangle(delta, slopes)
    Kp, Kd, _ = _rectangle_closed_form(delta, slopes)
    lin = model.linearize(point)
    np.testing.assert_allclose(lin.Kp, Kp, rtol=1e-10, atol=1e-12 * np.abs(Kp).max())
    np.testing.assert_allclose(lin.Kd, Kd, rtol=1e-12, atol=1e-12 * np.abs(Kd).max())
    np.testing.assert_allclose(lin.D, np.diag([MASS, MASS, INERTIA]), rtol=1e-15)


def test_rectangle_residual_is_the_hand_computed_force_and_weight_balance():
    """Q(q*, 0) = Σ F_i + m g (and the moments of f_t about the centre), no wrench."""
    delta, slopes, gravity = (6e-4, 9e-4), (0.3, -0.1), (0.0, -9.81)
    model, point = _rectangle(delta, slopes, gravity)
    _, _, residual = _rectangle_closed_form(delta, slopes)
    residual[1] += MASS * gravity[1]
    got = model.equilibrium(point).object_residual
    np.testing.assert_allclose(got, residual, rtol=1e-10, atol=1e-12 * np.abs(residual).max())
    np.testing.assert_allclose(model.linearize(point).residual, residual, rtol=1e-10)


def test_rectangle_squeeze_mode_has_the_closed_form_eigenvalues():
    """With c = 0 the squeeze x decouples: ``m λ² + 2 b_n λ + (k_nn1 + k_nn2) = 0``.

    The other four eigenvalues of A solve ``det(λ² D + λ Kd + Kp) = 0`` on the
    closed-form (y, θ) block. Together: the whole spectrum of A, by hand.
    """
    delta = (6e-4, 9e-4)
    model, point = _rectangle(delta)
    Kp, Kd, _ = _rectangle_closed_form(delta, (0.0, 0.0))
    lam = np.linalg.eigvals(model.linearize(point).A)
    squeeze = np.roots([MASS, Kd[0, 0], Kp[0, 0]])
    for root in squeeze:
        assert np.min(np.abs(lam - root)) <= 1e-9 * abs(root)
    D2, P2, Q2 = np.diag([MASS, INERTIA]), Kp[1:, 1:], Kd[1:, 1:]
    rest = [x for x in lam if np.min(np.abs(squeeze - x)) > 1e-6 * abs(x)]
    assert len(rest) == 4
    for x in rest:
        M = x**2 * D2 + x * Q2 + P2
        smallest = np.linalg.svd(M, compute_uv=False)[-1]
        assert smallest <= 1e-9 * np.linalg.norm(M, 2), (x, smallest)


def test_force_angle_on_the_loading_path_is_the_walton_hertz_ratio():
    """tan φ = f_t/f_n = 2c(1 − ν)/(2 − ν) at the equilibrium (theory: contact), any topology."""
    law = RUBBER
    nu = law.nu
    for name in TOPOLOGIES:
        model, _ref, p = _reference_grasp(name, 9)
        state = model.contacts(grasp_point(p), p.q)
        np.testing.assert_allclose(state.f_t / state.f_n, 2 * p.slopes * (1 - nu) / (2 - nu),
                                   rtol=1e-10)  # fmt: skip


def test_moving_the_object_along_the_tangent_lowers_the_tangential_displacement():
    """The model's sign: friction resists moving the object along +t relative to the pad."""
    model, _ref, p = _reference_grasp("fixture", 1, gravity=(0.0, 0.0))
    point = grasp_point(p)
    state = model.contacts(point, point.q)
    for i in range(model.k):
        q = point.q.copy()
        q[:2] += 1e-7 * state.tangents[i]
        np.testing.assert_allclose(model.contacts(point, q).dt[i] - state.dt[i], -1e-7, rtol=1e-6)


# ---------------------------------------------------------------------------
# closed forms: the 2R whole-arm finger's inertia and weight
# ---------------------------------------------------------------------------

ARM = dict(pad_radius=0.03, pad1_across=0.059, pad2_across=0.03, linear_density=0.5,
           pad_mass=0.02)  # fmt: skip


def _two_link_bodies(dims):
    """(frame, local position, mass, inertia) of every body of the 2R finger (uniform bars)."""
    L1, L2, a1, a2 = dims[:4]
    rho, mp, r = ARM["linear_density"], ARM["pad_mass"], ARM["pad_radius"]
    return [
        (1, (L1 / 2, 0.0), rho * L1, rho * L1**3 / 12),
        (2, (L2 / 2, 0.0), rho * L2, rho * L2**3 / 12),
        (1, (a1, ARM["pad1_across"]), mp, 0.5 * mp * r**2),
        (2, (a2, ARM["pad2_across"]), mp, 0.5 * mp * r**2),
    ]


def test_two_link_mass_matrix_is_the_textbook_closed_form():
    """D_g of a planar 2R arm of bars and pads; D = blkdiag(m, m, I_B, D_g).

    A body at (u, v) in link 1's frame adds ``m(u² + v²) + I`` to D11; one at
    (u, v) in link 2's frame adds ``m(L1² + u² + v² + 2L1(u cos q2 − v sin q2)) + I``
    to D11, ``m(u² + v² + L1(u cos q2 − v sin q2)) + I`` to D12 and
    ``m(u² + v²) + I`` to D22.
    """
    topo = gripper_topologies.load("whole_arm_2r", **ARM)
    model = GraspModel(topo, RUBBER)
    rng = np.random.default_rng(2)
    ref = Reference(topo, RUBBER)
    for _ in range(3):
        p = random_equilibrium(ref, rng)
        dims = p.dims * rng.uniform(0.8, 1.2, p.dims.size)
        p = replace(p, dims=dims)
        q2 = p.q[4]
        Dg = np.zeros((2, 2))
        for frame, (u, v), m, inertia in _two_link_bodies(dims):
            rr = u**2 + v**2
            if frame == 1:
                Dg[0, 0] += m * rr + inertia
                continue
            L1 = dims[0]
            cross = L1 * (u * math.cos(q2) - v * math.sin(q2))
            Dg += np.array([[m * (L1**2 + rr + 2 * cross) + inertia, m * (rr + cross) + inertia],
                            [m * (rr + cross) + inertia, m * rr + inertia]])  # fmt: skip
        D = model.linearize(grasp_point(p)).D
        np.testing.assert_allclose(D[:3, :3], np.diag([p.mass, p.mass, p.inertia]), rtol=1e-15)
        np.testing.assert_allclose(D[:3, 3:], 0.0, atol=0.0)
        np.testing.assert_allclose(D[3:, 3:], Dg, rtol=1e-12)


def test_feed_forward_torque_holds_the_links_weight_by_the_closed_form():
    """τ*(g) − τ*(0) = g Σ m ∂y_com/∂q: the torque that holds the bars and pads up.

    A body at (u, v) in link 1's frame has ``∂y/∂q1 = u cos q1 − v sin q1``; in link
    2's frame ``∂y/∂q1 = L1 cos q1 + u cos φ2 − v sin φ2``, ``∂y/∂q2 = u cos φ2 − v sin φ2``
    with ``φ2 = q1 + q2``. The contact reactions do not depend on gravity at fixed q.
    """
    topo = gripper_topologies.load("whole_arm_2r", **ARM)
    model = GraspModel(topo, RUBBER)
    ref = Reference(topo, RUBBER)
    p = random_equilibrium(ref, np.random.default_rng(4))
    g0 = 9.81
    q1, q2 = p.q[3:]
    phi2 = q1 + q2
    expected = np.zeros(2)
    for frame, (u, v), m, _inertia in _two_link_bodies(p.dims):
        if frame == 1:
            expected[0] += g0 * m * (u * math.cos(q1) - v * math.sin(q1))
        else:
            expected[0] += g0 * m * (p.dims[0] * math.cos(q1) + u * math.cos(phi2)
                                     - v * math.sin(phi2))  # fmt: skip
            expected[1] += g0 * m * (u * math.cos(phi2) - v * math.sin(phi2))
    with_g = model.equilibrium(grasp_point(replace(p, gravity=np.array([0.0, -g0])))).tau_star
    without = model.equilibrium(grasp_point(replace(p, gravity=np.zeros(2)))).tau_star
    np.testing.assert_allclose(with_g - without, expected, rtol=1e-10)


# ---------------------------------------------------------------------------
# closed forms: the controller (docs/theory/dynamics.rst)
# ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "S"),
    [("whole_arm_2r", J), ("two_finger_2r", np.kron(np.eye(2), J)),
     ("whole_arm_3r", np.block([[J, np.zeros((2, 1))], [np.zeros((1, 3))]]))],
)  # fmt: skip
def test_scalar_pd_gains_add_kps_i_plus_kpas_s_to_the_joint_stiffness(name, S):
    """τ = τ* − (kps I + kpas S)(q_g − q_g*) − (kds I + kdas S) q_g' with each topology's S."""
    model = MODELS[name]
    _m, _ref, p = _reference_grasp(name, 3)
    gains = np.array([40.0, -7.0, 3.0, 1.5])
    lin = model.linearize(grasp_point(replace(p, gains=gains)))
    lin0 = model.linearize(grasp_point(replace(p, gains=np.zeros(4))))
    eye = np.eye(S.shape[0])
    np.testing.assert_allclose(lin.Kp[3:, 3:] - lin0.Kp[3:, 3:], 40.0 * eye - 7.0 * S, atol=1e-9)
    np.testing.assert_allclose(lin.Kp[:3] - lin0.Kp[:3], 0.0, atol=1e-9)
    np.testing.assert_allclose(lin.Kd[3:, 3:] - lin0.Kd[3:, 3:], 3.0 * eye + 1.5 * S, atol=1e-12)
    np.testing.assert_allclose(lin.Kd[:3] - lin0.Kd[:3], 0.0, atol=1e-12)


@pytest.mark.parametrize("structure", ["diagonal", "full"])
def test_diagonal_and_full_gains_are_laid_out_as_documented(structure):
    """``diagonal``: diag(kp_j), diag(kd_j); ``full``: upper triangles row by row (Controller)."""
    topo = gripper_topologies.load("whole_arm_2r")
    model = GraspModel(topo, RUBBER, structure)
    ref = Reference(topo, RUBBER)
    p = random_equilibrium(ref, np.random.default_rng(3), gains=np.zeros(4))
    if structure == "diagonal":
        gains = np.array([11.0, 13.0, 2.0, 3.0])
        kp, kd = np.diag([11.0, 13.0]), np.diag([2.0, 3.0])
    else:  # kp_s_00, kp_s_01, kp_s_11, kp_as_01, kd_s_00, kd_s_01, kd_s_11, kd_as_01
        gains = np.array([11.0, 2.0, 13.0, 5.0, 2.0, 0.5, 3.0, -0.7])
        kp = np.array([[11.0, 2.0], [2.0, 13.0]]) + 5.0 * np.array([[0, 1], [-1, 0]])
        kd = np.array([[2.0, 0.5], [0.5, 3.0]]) - 0.7 * np.array([[0, 1], [-1, 0]])
    lin = model.linearize(grasp_point(replace(p, gains=gains)))
    lin0 = model.linearize(grasp_point(replace(p, gains=np.zeros(model.controller.n_gains))))
    np.testing.assert_allclose(lin.Kp[3:, 3:] - lin0.Kp[3:, 3:], kp, atol=1e-9)
    np.testing.assert_allclose(lin.Kd[3:, 3:] - lin0.Kd[3:, 3:], kd, atol=1e-12)


def test_full_controller_reproduces_any_matrix():
    ctrl = Controller("full", 3)
    rng = np.random.default_rng(0)
    gains = rng.standard_normal(ctrl.n_gains)
    kp, kd = ctrl.matrices(gains, np.zeros((3, 3)))
    iu = np.triu_indices(3)
    np.testing.assert_allclose(_sym(kp)[iu], gains[:6])
    np.testing.assert_allclose(_skew(kp)[np.triu_indices(3, 1)], gains[6:9])
    np.testing.assert_allclose(_sym(kd)[iu], gains[9:15])


# ---------------------------------------------------------------------------
# the linearisation is the slope of the reference's forces
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("name", TOPOLOGIES)
def test_kp_and_kd_are_the_slopes_of_the_independent_reference_forces(name):
    """Central differences of the *reference's* Q(q, q') (tests/reference.py), not the model's.

    Step h = 1e-3·min δn: truncation ~h²·Q'''/Q' ~ 1e-6 relative for Hertz's δn^{3/2};
    Kd is exact (Q is linear in q').
    """
    model, ref, p = _reference_grasp(name, 7)
    lin = model.linearize(grasp_point(p))
    h = 1e-3 * min(c["dn"] for c in ref.contacts(p.q, p.dims, p.geometry))
    n, zero = ref.n, np.zeros(ref.n)
    Kp, Kd = np.empty((n, n)), np.empty((n, n))
    for j in range(n):
        e = np.zeros(n)
        e[j] = 1.0
        Kp[:, j] = -(ref.force(p.q + h * e, zero, p) - ref.force(p.q - h * e, zero, p)) / (2 * h)
        Kd[:, j] = -(ref.force(p.q, e, p) - ref.force(p.q, -e, p)) / 2
    assert rel_error(lin.Kp, Kp) < 1e-5
    assert rel_error(lin.Kd, Kd) < 1e-9


# ---------------------------------------------------------------------------
# coin snapping (the multi-contact paper): curvature and preload
# ---------------------------------------------------------------------------


def test_coin_snapping_makes_kp_indefinite_at_the_predicted_preload():
    """The multi-contact paper: a preload beyond a threshold destabilises a compliant grasp.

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

    def lin_at(delta):
        dims = np.array([-(a + r - delta), 0.0, a + r - delta, 0.0])
        point = GraspPoint(q=np.zeros(3), dims=dims, gains=np.zeros(0), geometry=geometry,
                           slopes=np.zeros(2), mass=0.2, inertia=2e-4)  # fmt: skip
        return model.linearize(point).Kp

    def lam_min(delta):
        Kp = lin_at(delta)
        return np.linalg.eigvalsh(_sym(Kp)).min() / np.abs(Kp).max()

    def yy(delta):
        return 2 * k_t - 2 * k_n * delta / (rho + r - delta)

    def tt(delta):
        return 2 * k_t * a**2 - 2 * k_n * delta * (a + r - delta) * (a - rho) / (rho + r - delta)

    delta = 1e-3
    Kp = lin_at(delta)
    np.testing.assert_allclose(np.diag(Kp), [2 * k_n, yy(delta), tt(delta)], rtol=1e-9)
    hi = 0.5 * rho
    predicted = min(brentq(yy, 1e-9, hi), brentq(tt, 1e-9, hi))
    assert lam_min(0.98 * predicted) > 0
    assert lam_min(1.02 * predicted) < 0
    found = brentq(lam_min, 0.5 * predicted, 1.5 * predicted, xtol=1e-14)
    np.testing.assert_allclose(found, predicted, rtol=1e-6)


# ---------------------------------------------------------------------------
# physical laws, for any grasp (hypothesis)
# ---------------------------------------------------------------------------

seeds = st.integers(min_value=0, max_value=2**32 - 1)


@PROPERTY
@given(name=st.sampled_from(TOPOLOGIES), seed=seeds)
def test_contact_damping_dissipates_energy(name, seed):
    """With the controller's damping off, Kd is symmetric positive semi-definite.

    The contacts' viscous forces do power ``−Σ b_n w δn'² + b_t w δt'² ≤ 0``, so the
    quadratic form ``q'ᵀ Kd q'`` is the dissipated power and cannot be negative;
    and each contact dissipates along its own normal motion.
    """
    model, ref, p = _reference_grasp(name, seed)
    gains = np.array([25.0, 8.0, 0.0, 0.0]) if model.n_g else np.zeros(0)
    Kd = model.linearize(grasp_point(replace(p, gains=gains))).Kd
    scale = np.abs(Kd).max()
    assert np.abs(_skew(Kd)).max() <= 1e-12 * scale
    assert np.linalg.eigvalsh(_sym(Kd)).min() >= -1e-12 * scale
    grad_dn, _ = ref.gradients(p)
    for v in grad_dn:  # moving along one contact's normal dissipates at least b_n w |∇δn|⁴
        assert v @ Kd @ v >= (1 - 1e-9) * RUBBER.b_n * (v @ v) ** 2


@PROPERTY
@given(name=st.sampled_from(TOPOLOGIES), seed=seeds, law=st.sampled_from(["rubber", "springs"]))
def test_passive_grasp_without_friction_loading_has_a_symmetric_stiffness(name, seed, law):
    """c = 0 and the controller off: Kp is a Hessian of potential energy, hence symmetric.

    Normal preload, curvature, link weights under gravity and the contacts'
    elastic springs are all conservative; the skew part comes only from Walton's
    loading (c ≠ 0) and the controller's kpas (docs/theory/model.rst, §4). Exact (to
    rounding) with the material points at the overlap's ends.
    """
    _model, _ref, p = _reference_grasp(name, seed, law, slopes=np.zeros(MODELS[name].k),
                                      gains=np.zeros(4) if MODELS[name].n_g else None)  # fmt: skip
    models = MODELS if law == "rubber" else SPRING_MODELS
    Kp = models[name].linearize(grasp_point(p)).Kp
    assert np.abs(_skew(Kp)).max() <= 1e-10 * np.abs(Kp).max()


@PROPERTY
@given(name=st.sampled_from(TOPOLOGIES), seed=seeds,
       factor=st.floats(-3.0, 3.0).filter(lambda x: abs(x) > 0.05))  # fmt: skip
def test_stiffness_skew_part_scales_linearly_with_the_tangential_loading_slope(name, seed, factor):
    """Kp is affine in the slopes c with a symmetric c = 0 part, so skew(Kp(λc)) = λ skew(Kp(c)).

    Walton's coupling ``∂f_t/∂δn = ½ k_t c √δn`` and the tangential preload
    ``f_t = k_t c δn^{3/2}`` are both linear in c at a fixed overlap.
    """
    model, _ref, p = _reference_grasp(name, seed, gains=np.array([30.0, 0.0, 2.0, 1.0])
                                      if MODELS[name].n_g else None)  # fmt: skip
    base = model.linearize(grasp_point(p)).Kp
    scaled = model.linearize(grasp_point(replace(p, slopes=factor * p.slopes))).Kp
    scale = np.abs(base).max()
    assert np.abs(_skew(base)).max() > 1e-6 * scale  # there is a skew part to scale
    np.testing.assert_allclose(_skew(scaled), factor * _skew(base), atol=1e-10 * scale)


def _rotated(topology, dims, psi):
    """The topology with every chain base rotated by ψ about the world origin."""
    names = list(topology.dimension_names)

    def val(v):
        return dims[names.index(v)] if isinstance(v, str) else float(v)

    chains = []
    for c in topology.chains:
        x, y = val(c.base_x), val(c.base_y)
        xr, yr = math.cos(psi) * x - math.sin(psi) * y, math.sin(psi) * x + math.cos(psi) * y
        chains.append(replace(c, base_x=xr, base_y=yr, base_angle=val(c.base_angle) + psi))
    return replace(topology, chains=tuple(chains))


@pytest.mark.parametrize("name", TOPOLOGIES)
def test_whole_grasp_stiffness_is_frame_invariant(name):
    """Rotating the object, the gripper's base, gravity and the loads by ψ rotates Kp, Kd, D.

    With ``T = blkdiag(R(ψ), 1, I)`` (object translation rotates, θ and the joints
    do not), ``Kp' = T Kp Tᵀ`` and likewise Kd and D: the physics has no preferred
    direction.
    """
    psi = 0.7
    model = MODELS[name]
    _m, _ref, p = _reference_grasp(name, 12)
    rotated = GraspModel(_rotated(model.topology, p.dims, psi), model.contact_law)
    Rz = np.array([[math.cos(psi), -math.sin(psi)], [math.sin(psi), math.cos(psi)]])
    q = p.q.copy()
    q[:2], q[2] = Rz @ p.q[:2], p.q[2] + psi
    wrench = np.concatenate([Rz @ p.wrench[:2], p.wrench[2:]])
    p_rot = replace(p, q=q, gravity=Rz @ p.gravity, wrench=wrench)
    T = np.eye(model.n)
    T[:2, :2] = Rz
    lin, lin_rot = model.linearize(grasp_point(p)), rotated.linearize(grasp_point(p_rot))
    for m in ("Kp", "Kd", "D"):
        want = T @ getattr(lin, m) @ T.T
        assert rel_error(getattr(lin_rot, m), want) < 1e-11, m
    np.testing.assert_allclose(lin_rot.residual, T @ lin.residual, atol=1e-9)


# ---------------------------------------------------------------------------
# errors
# ---------------------------------------------------------------------------


def test_bad_inputs_raise_clear_errors():
    model = MODELS["whole_arm_2r"]
    _m, _ref, p = _reference_grasp("whole_arm_2r", 0)
    point = grasp_point(p)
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
