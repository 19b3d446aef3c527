"""Tests of codesign.stability.Simulator: the nonlinear simulation agrees with the linearisation."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import gripper_topologies
from codesign.contact import HertzWalton, LinearSpring
from codesign.errors import ModelError
from codesign.model import ContactGeometry, GraspModel, GraspPoint
from codesign.stability import Simulator, fit_exponential_rate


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
    assert abs(result.rate - sigma) <= 0.1 * sigma
    assert result.rate == pytest.approx(result.predicted_rate, rel=0.1)


@pytest.mark.slow
def test_snapping_grasp_with_an_unstable_eigenvalue_grows():
    # squeezed along the major axis beyond the coin-snapping preload (see test_model)
    law = LinearSpring(k_n=2e4, k_t=1e3, mu=0.8, b_n=2.0, b_t=2.0)
    model, point = _ellipse_in_fixture(law, 0.06, 0.04, 0.03, 3.5e-3, "major")
    sigma = model.linearize(point).decay_rate
    assert sigma < 0
    result = Simulator(model).run(point, perturbation=0.01)
    assert result.verdict == "grows"
    assert abs(result.rate - sigma) <= 0.1 * abs(sigma)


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
