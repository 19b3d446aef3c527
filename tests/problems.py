"""Shared problem factories for the tests (not a test module)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

import gripper_topologies
from codesign.contact import HertzWalton, LinearSpring
from codesign.model import GraspModel, GraspPoint
from codesign.stability import criterion

RUBBER = HertzWalton(G=0.5e6, nu=0.47, mu=0.8, b_n=100.0, b_t=100.0)
SPRINGS = LinearSpring(k_n=2e4, k_t=1e4, mu=0.8, b_n=20.0, b_t=20.0)


def nominal_joints(topology, rng=None, spread=0.0):
    """The topology's nominal joint values (mid-range if none), optionally jittered."""
    if topology.q_nominal is not None:
        q_g = np.array(topology.q_nominal, dtype=float)
    else:
        lo, hi = topology.joint_lower, topology.joint_upper
        q_g = 0.5 * (np.clip(lo, -1.0, 1.0) + np.clip(hi, -1.0, 1.0))
    if rng is not None and spread:
        q_g = q_g + spread * rng.uniform(-1, 1, q_g.shape)
    return q_g


def pad_jacobians_by_central_differences(kin, q, d, h=1e-6) -> np.ndarray:
    """(k, 2, n_g) Jacobians of the pad centres of ``kin`` at (q, d), by central differences."""
    t = kin.topology
    J = np.zeros((t.n_pads, 2, t.n_joints))
    for j in range(t.n_joints):
        e = np.zeros(t.n_joints)
        e[j] = h
        plus = np.array(kin.forward(q_g=q + e, dims=d)["pad_centres"], dtype=float)
        minus = np.array(kin.forward(q_g=q - e, dims=d)["pad_centres"], dtype=float)
        J[:, :, j] = ((plus - minus) / (2 * h)).T
    return J


def random_grasp(model: GraspModel, rng, slopes=None, gravity=(0.0, -9.81), balanced=True):
    """A random grasp in contact at every pad, balanced by an external wrench.

    The object sits at a random pose; each contact point is put under its pad
    (``p = y_cc − (r − δn) ν``) with a random outward normal, overlap and
    curvature, so every contact is active. The external wrench is set to cancel
    the object's net load, which makes the configuration an equilibrium.
    """
    topo = model.topology
    q_g = nominal_joints(topo, rng, spread=0.2)
    pose = np.array([0.02, 0.17, 0.0]) + rng.uniform(-0.02, 0.02, 3)  # object [m, m, rad]
    q = np.concatenate([pose, q_g])
    dims = topo.dimension_nominal
    angles = rng.uniform(0, 2 * np.pi, model.k)
    normals = np.column_stack([np.cos(angles), np.sin(angles)])
    dn = rng.uniform(3e-4, 1.5e-3, model.k)
    curvature = rng.uniform(0.0, 15.0, model.k)
    curvature[0] = 0.0  # always exercise a flat feature
    geometry = model.place_object_contacts(q, dims, dn, normals, curvature)
    if slopes is None:
        bound = model.contact_law.slope_bound()
        slopes = rng.uniform(-0.5, 0.5, model.k) * bound
    point = GraspPoint(
        q=q,
        dims=dims,
        gains=rng.uniform(1.0, 50.0, model.controller.n_gains),
        geometry=geometry,
        slopes=np.asarray(slopes, dtype=float),
        mass=0.6,
        inertia=2.5e-3,
        gravity=np.asarray(gravity, dtype=float),
    )
    if balanced:
        residual = model.equilibrium(point).object_residual
        point = replace(point, wrench=-residual)
    return point


def all_models(law=RUBBER, controller="scalar"):
    """One model per available topology."""
    return {
        name: GraspModel(gripper_topologies.load(name), law, controller)
        for name in gripper_topologies.available()
    }


WHOLE_ARM_GAIN_LO, WHOLE_ARM_GAIN_HI = [0, -1e4, 0, -100], [1e4, 1e4, 100, 100]


def whole_arm_ellipse():
    """The whole-arm paper's ellipse (a = 0.12, b = 0.08 m) held by the 2R whole-arm finger under
    gravity.

    The contacts are the boundary samples nearest to the pads at the paper's joint
    angles. Returns the model, the co-design problem and the combination.
    """
    from codesign.contact import rubber_like
    from codesign.model import ContactGeometry
    from codesign.nlp import Combination, GraspProblem
    from codesign.objects import Ellipse

    law = rubber_like()
    topology = gripper_topologies.load("whole_arm_2r")
    model = GraspModel(topology, law, "scalar")
    shape = Ellipse(0.12, 0.08)
    mass = shape.mass_properties(950.0, 0.06)
    pose = np.array([0.02, 0.17, 0.0])
    boundary, outline = shape.sample(36), shape.sample(32)
    fk = model.kinematics.forward(q_g=topology.q_nominal, dims=topology.dimension_nominal)
    pads = np.array(fk["pad_centres"]).T
    world = boundary.points - mass.centroid + pose[:2]
    idx = [int(np.argmin(np.linalg.norm(world - p, axis=1))) for p in pads]
    comb = Combination(
        ContactGeometry.from_boundary(boundary, idx, mass.centroid), pose, mass.mass,
        mass.inertia, outline.points - mass.centroid, outline.normals,
        np.full(2, law.penetration(0.03, 5.0, 0.0)[0]), np.zeros(2),
        gravity=np.array([0.0, -9.81]),
    )  # fmt: skip
    problem = GraspProblem(model, f_min=1.0, f_max=50.0, gain_lower=WHOLE_ARM_GAIN_LO,
                           gain_upper=WHOLE_ARM_GAIN_HI, friction_margin=0.8,
                           clearance=0.01)  # fmt: skip
    return model, problem, comb


def assert_within_limits(problem, point):
    """Every limit of Algorithm 6.2, evaluated from the model (not from the planner)."""
    model = problem.model
    eq = model.equilibrium(point)
    lin = model.linearize(point)
    contacts = eq.contacts
    mu = model.contact_law.mu
    assert np.max(np.abs(eq.object_residual)) < 1e-5
    assert np.all(contacts.dn > 0)
    assert np.all(contacts.f_n >= problem.f_min * (1 - 1e-6))
    assert np.all(np.hypot(contacts.f_n, contacts.f_t) <= problem.f_max * (1 + 1e-6))
    assert np.all(np.abs(contacts.f_t) <= mu * contacts.f_n)
    assert np.all(np.abs(eq.tau_star) <= problem.torque_limits * (1 + 1e-6))
    assert bool(criterion(lin.D, lin.Kp, lin.Kd).certified)
    assert np.max(np.linalg.eigvals(lin.A).real) < 0
