"""The nonlinear simulator against physical laws, measured with the independent reference.

Energy, overlaps, inertia and eigenvalues here come from ``tests/reference.py``
(numpy, from the theory pages (docs/theory/)), never from ``codesign.model``; the simulator
(``codesign.stability.Simulator``) only integrates.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from reference import Reference, random_equilibrium
from scipy.integrate import solve_ivp

import gripper_topologies
from codesign.contact import HertzCoulomb, HertzWalton, LinearSpring
from codesign.model import ContactGeometry, GraspModel, GraspPoint
from codesign.stability import Simulator

CONSERVATIVE = {
    "linear-springs": LinearSpring(k_n=2e4, k_t=1e4, mu=0.8),
    "hertz-stick": HertzCoulomb(G=0.5e6, nu=0.47, mu=0.8, k_stick=1e4),
}
#: |E(t) − E(0)| / (E(0) − E*) allowed: DOP853 at rtol 1e-11 drifts ~5e-10 over the run
#: (measured on all four cases); 1e-7 leaves a factor 200, far below the O(1) error of a
#: force that is not the gradient of the energy used here
ENERGY_DRIFT = 1e-7
MAX_RHS_CALLS = 100_000  # the runs take 5–7 thousand


def grasp_point(p) -> GraspPoint:
    g = p.geometry
    return GraspPoint(q=p.q, dims=p.dims, gains=p.gains, slopes=p.slopes, mass=p.mass,
                      inertia=p.inertia, tau_star=p.tau_star, wrench=p.wrench, gravity=p.gravity,
                      geometry=ContactGeometry(g.points, g.normals, g.curvature))  # fmt: skip


def _energy(ref, p, z):
    """Kinetic + contact + gravity energy − work of the constant wrench and feed-forward [J]."""
    n = ref.n
    q, qd, s = z[:n], z[n : 2 * n], z[2 * n :]
    E = 0.5 * qd @ ref.mass_matrix(q[3:], p.dims, p.mass, p.inertia) @ qd
    for i, c in enumerate(ref.contacts(q, p.dims, p.geometry)):
        E += ref.law.potential(c["R"], c["dn"], s[i])
    E -= p.mass * p.gravity @ q[:2] + p.wrench @ q[:3]
    _, bodies, _ = ref.chain_pose(q[3:], p.dims)
    E -= sum(b.mass * p.gravity @ b.com for b in bodies)
    return E - (p.tau_star @ q[3:] if ref.n_g else 0.0)


@pytest.mark.slow
@pytest.mark.parametrize("law", sorted(CONSERVATIVE))
@pytest.mark.parametrize("name", ["fixture", "whole_arm_2r"])
def test_nonlinear_simulation_conserves_energy_without_damping_and_control(name, law):
    """No contact damping, no PD gains (only the constant feed-forward): E is constant.

    The laws are conservative (linear springs; Hertz with a tangential stick
    spring: ``V = 2/5 k_n δn^{5/2} + ½ k s²``); the simulator's tangential state s
    follows the relative motion of the material points, so the contact forces do
    exactly the work −dV/dt. Gravity is on (object and links). 0.2 s, from a
    perturbation of 2 % of the smallest overlap; no contact may open or slip.
    """
    contact_law = CONSERVATIVE[law]
    topology = gripper_topologies.load(name)
    model, ref = GraspModel(topology, contact_law), Reference(topology, contact_law)
    rng = np.random.default_rng(0)
    p = random_equilibrium(ref, rng, slopes=np.zeros(ref.k),
                           gains=np.zeros(4) if ref.n_g else None)  # fmt: skip
    p = replace(p, tau_star=ref.tau_star(p))
    sim = Simulator(model)
    values = {"q_star": p.q, "dims": p.dims, "gains": p.gains, "tau_star": p.tau_star,
              "points": p.geometry.points.T, "normals": p.geometry.normals.T,
              "curvature": p.geometry.curvature, "wrench": p.wrench, "gravity": p.gravity,
              "mass": p.mass, "inertia": p.inertia}  # fmt: skip
    pars = [np.asarray(values[name], dtype=float) for name in sim.rhs.name_in()[1:]]
    calls = [0]

    def rhs(_t, z):
        calls[0] += 1
        if calls[0] > MAX_RHS_CALLS:  # a grasp that flies apart: fail, do not integrate for ever
            raise RuntimeError(f"more than {MAX_RHS_CALLS} right-hand side evaluations")
        return np.asarray(sim.rhs(z, *pars)).ravel()

    # the reference's equilibrium is the simulator's: at rest it does not accelerate
    rest = np.concatenate([p.q, np.zeros(ref.n), ref.walton_dt(p.q, p)])
    D = ref.mass_matrix(p.q[3:], p.dims, p.mass, p.inertia)
    f_max = ref.contact_forces(p.q, p).max()
    np.testing.assert_allclose(D @ rhs(0.0, rest)[ref.n : 2 * ref.n], 0.0, atol=1e-8 * f_max)
    dn_min = min(c["dn"] for c in ref.contacts(p.q, p.dims, p.geometry))
    q0 = p.q + 0.02 * dn_min * rng.standard_normal(ref.n)
    z0 = np.concatenate([q0, np.zeros(ref.n), ref.walton_dt(q0, p)])
    sol = solve_ivp(rhs, (0.0, 0.2), z0, method="DOP853", rtol=1e-11, atol=1e-14,
                    t_eval=np.linspace(0.0, 0.2, 101))  # fmt: skip
    assert sol.success, sol.message
    for z in sol.y.T[::10]:  # the law stays the same: closed and sticking
        for c in ref.contacts(z[: ref.n], p.dims, p.geometry):
            assert c["dn"] > 0
    E = np.array([_energy(ref, p, z) for z in sol.y.T])
    excess = E[0] - _energy(ref, p, rest)  # energy of the perturbation
    assert excess > 0
    assert np.max(np.abs(E - E[0])) <= ENERGY_DRIFT * excess, np.max(np.abs(E - E[0])) / excess


@pytest.mark.slow
@pytest.mark.parametrize("name", ["fixture", "whole_arm_2r"])
def test_damped_grasp_decays_at_the_rate_of_the_reference_eigenvalues(name):
    """Nonlinear decay from a 1 % perturbation of the slowest mode = −max Re λ of the reference A.

    Tolerance 2 %: the nonlinear terms are of the order of the perturbation (1 %)
    and the envelope fit adds less than that (measured: agreement to 0.1 %).
    """
    law = HertzWalton(G=0.5e6, nu=0.47, mu=0.8, b_n=20.0, b_t=20.0)
    topology = gripper_topologies.load(name)
    model, ref = GraspModel(topology, law), Reference(topology, law)
    rng = np.random.default_rng(1)
    p = random_equilibrium(ref, rng, gains=np.array([50.0, 0.0, 2.0, 0.0]) if ref.n_g else None)
    sigma = ref.linearize(p).decay_rate
    assert sigma > 0
    # the simulator integrates the model: first the model's linear decay must be the reference's
    np.testing.assert_allclose(model.linearize(grasp_point(p)).decay_rate, sigma, rtol=1e-8)
    result = Simulator(model).run(grasp_point(p), perturbation=0.01)
    assert result.success and result.verdict == "decays", result.verdict
    assert abs(result.rate - sigma) <= 0.02 * sigma, (result.rate, sigma)
