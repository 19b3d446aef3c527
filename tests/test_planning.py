"""Tests of codesign.planning (Algorithm 6.2) against independent references.

The references are built here from the model and the force module alone: an
exhaustive loop over every combination with ``nlp.solve`` started from a
brute-force inverse kinematics written in this file, limits checked from the
model's own equilibrium and linearisation, and boundary points checked against
the ellipse's implicit equation.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from problems import assert_within_limits
from scipy.optimize import least_squares

import gripper_topologies
from codesign.contact import HertzWalton, rubber_like
from codesign.forces import contact_loading, distribute_forces
from codesign.model import ContactGeometry, GraspModel
from codesign.nlp import Combination, GraspProblem, NLPOptions, build_nlp
from codesign.objects import Circle, Ellipse
from codesign.planning import Planner, PlanOptions
from codesign.scenario import ObjectScenario

SEMI = (0.12, 0.08)  # ellipse semi-axes [m] (the whole-arm paper)
POSE = np.array([0.02, 0.17, 0.0])  # the whole-arm paper's object pose [m, m, rad]
FREE = ("base_x", "base_y")
GAINS = ([0.0, -1e4, 0.0, -100.0], [1e4, 1e4, 100.0, 100.0])


def _problem(law=None, f_min=1.0, f_max=50.0):
    topo = gripper_topologies.load("whole_arm_2r")
    model = GraspModel(topo, rubber_like() if law is None else law, "scalar")
    return GraspProblem(model, f_min=f_min, f_max=f_max, gain_lower=GAINS[0],
                        gain_upper=GAINS[1], friction_margin=0.8, clearance=0.01)  # fmt: skip


def _nlp(problem):
    options = NLPOptions(stability="criterion", omega0=900.0, ipopt=(("max_iter", 100),))
    return build_nlp(problem, options)


@pytest.fixture(scope="module")
def setup():
    problem = _problem()
    scenario = ObjectScenario.from_shape("ellipse", Ellipse(*SEMI), POSE, density=950.0,
                                         thickness=0.06, gravity=(0.0, -9.81))  # fmt: skip
    return problem, _nlp(problem), scenario


_FK = {}


def _grid_fk(model, n):
    """The model's forward kinematics mapped over n joint vectors (pad centres only)."""
    if n not in _FK:
        _FK[n] = model.kinematics.forward.map(n)
    return _FK[n]


def _reference_starts(model, targets, lo, hi, n=2):
    """Brute-force IK: joints on a grid, the base by translation, then least squares."""
    topo = model.topology
    dims = 0.5 * (lo + hi)
    dims0 = dims.copy()
    ib = [topo.dimension_index(name) for name in FREE]
    dims0[ib] = 0.0
    q = np.array(list(itertools.product(np.linspace(-math.pi, math.pi, 61),
                                        np.linspace(-2.96, 2.96, 61))))  # fmt: skip
    pads = np.array(_grid_fk(model, len(q))(q.T, dims0)[0]).T.reshape(len(q), 2, 2)
    base = targets[0] - pads[:, 0]  # pad 1 on its target by translating the base
    miss = np.linalg.norm(pads[:, 1] + base - targets[1], axis=1)
    best = [(miss[i], q[i], base[i]) for i in np.argsort(miss)]

    def residual(z):
        d = dims.copy()
        d[ib] = z[2:]
        pads = np.array(model.kinematics.forward(q_g=z[:2], dims=d)["pad_centres"]).T
        return (pads - targets).ravel()

    z_lo = np.concatenate([topo.joint_lower, lo[ib]])
    z_hi = np.concatenate([topo.joint_upper, hi[ib]])
    starts = []
    for _, q, base in best[:40]:
        z0 = np.clip(np.concatenate([q, base]), z_lo, z_hi)
        sol = least_squares(residual, z0, bounds=(z_lo, z_hi), xtol=1e-14, ftol=1e-14)
        if np.max(np.abs(sol.fun)) < 1e-7 and all(np.max(np.abs(sol.x[:2] - s[0])) > 1e-3
                                                   for s in starts):  # fmt: skip
            d = dims.copy()
            d[ib] = sol.x[2:]
            starts.append((sol.x[:2], d))
        if len(starts) == n:
            break
    return starts


def _exhaustive(problem, nlp, scenario, samples, lo, hi, staged):
    """Every combination: force stage, brute-force IK, nlp.solve; the verified grasps."""
    model, law = problem.model, problem.model.contact_law
    boundary = scenario.shape.sample(samples)
    points, normals = boundary.points - scenario.centroid, boundary.normals
    outline = scenario.shape.sample(problem.outline_samples)
    mu = float(law.force_ratio(problem.slope_max))
    weight = np.array([*(scenario.mass * scenario.gravity), 0.0])
    found = {}
    for i, j in itertools.permutations(range(samples), 2):
        rows = [i, j]
        fd = distribute_forces(points[rows], normals[rows], weight, mu, problem.f_min,
                               problem.f_max)  # fmt: skip
        if not fd.feasible:
            continue
        load = contact_loading(law, points[rows], normals[rows], boundary.rho[rows], 0.03,
                               fd.f_n, fd.f_t)  # fmt: skip
        geometry = ContactGeometry(points[rows], normals[rows], boundary.curvature[rows])
        comb = Combination(geometry, scenario.pose, scenario.mass, scenario.inertia,
                           outline.points - scenario.centroid, outline.normals, load.dn, load.c,
                           gravity=scenario.gravity)  # fmt: skip
        targets = load.pad_centres + scenario.pose[:2]  # θ = 0: body axes = world axes
        for q0, d0 in _reference_starts(model, targets, lo, hi):
            result = nlp.solve(comb, lo, hi, dims0=d0, q_g0=q0, staged=staged)
            if result.success:
                found[(i, j)] = float(np.sum(result.f_n**2 + result.f_t**2))
                break
    return found


@pytest.mark.slow
@pytest.mark.parametrize("staged", [True, False])
def test_plan_picks_the_least_force_stable_grasp_of_exhaustive_evaluation(setup, staged):
    problem, nlp, scenario = setup
    planner = Planner(nlp, PlanOptions(samples=10, staged=staged))
    plan = planner.plan(scenario, problem.model.topology.dimension_nominal, free=FREE)
    lo, hi = planner.bounds(problem.model.topology.dimension_nominal, FREE)
    found = _exhaustive(problem, nlp, scenario, 10, lo, hi, staged)
    assert found, "the reference finds no stable grasp: the test set-up is wrong"
    best = min(found.values())
    assert plan.success
    assert_within_limits(problem, plan.best.result.point)
    for grasp in plan.ranking:  # the pruning's premise: the force QP bounds the NLP below
        assert grasp.total_force >= grasp.force_bound * (1 - 1e-6)
    if not staged:
        # free forces: the reference's starts (force-stage penetrations) are weaker than
        # the planner's, so it must find at least as little force
        assert plan.best.total_force <= best * (1 + 1e-6)
        return
    np.testing.assert_allclose(plan.best.total_force, best, rtol=1e-6)
    pair = tuple(plan.combinations[plan.best.combination].tolist())
    assert pair in found
    np.testing.assert_allclose(found[pair], best, rtol=1e-6)
    assert plan.n_solves < len(found) + 10  # the bound saved solves (exhaustive: all)


def test_first_feasible_grasp_meets_every_limit_of_the_model(setup):
    problem, nlp, scenario = setup
    planner = Planner(nlp, PlanOptions(samples=12, staged=False, first_feasible=True))
    plan = planner.plan(scenario, problem.model.topology.dimension_nominal, free=FREE)
    assert plan.success
    assert_within_limits(problem, plan.best.result.point)
    assert np.sum(plan.status == "Solve_Succeeded") == 1  # it stopped at the first


def test_preselection_does_not_change_the_plan(setup):
    problem, nlp, scenario = setup
    dims = problem.model.topology.dimension_nominal
    with_pre = Planner(nlp, PlanOptions(samples=12)).plan(scenario, dims, free=FREE)
    without = Planner(nlp, PlanOptions(samples=12, preselect=False)).plan(scenario, dims, FREE)
    assert with_pre.success and without.success
    np.testing.assert_allclose(with_pre.best.total_force, without.best.total_force, rtol=1e-9)
    assert np.sum(with_pre.status == "Preselect_Rejected") > 0


@pytest.mark.slow
def test_the_geometry_screen_skips_only_combinations_the_full_nlp_fails_and_keeps_the_plan(setup):
    problem, nlp, scenario = setup
    dims = problem.model.topology.dimension_nominal
    plain = Planner(nlp, PlanOptions(samples=20)).plan(scenario, dims, free=FREE)
    screened = Planner(nlp, PlanOptions(samples=20, screen=True)).plan(scenario, dims, free=FREE)
    assert plain.success and screened.success
    assert screened.best.combination == plain.best.combination
    np.testing.assert_allclose(screened.best.total_force, plain.best.total_force, rtol=1e-9)
    skipped = np.flatnonzero(screened.status == "Screen_Infeasible")
    assert skipped.size > 0  # at 20 samples two combinations are screened out
    assert not np.isin(plain.status[skipped], ["Solve_Succeeded"]).any()  # the full NLP fails
    assert all("without the stability constraints" in m for m in screened.message[skipped])


def test_continuous_mode_finds_boundary_points_no_worse_than_the_samples(setup):
    problem, nlp, scenario = setup
    dims = problem.model.topology.dimension_nominal
    discrete = Planner(nlp, PlanOptions(samples=12)).plan(scenario, dims, free=FREE)
    cont = Planner(nlp, PlanOptions(samples=12, mode="continuous", multistart=1, rounds=2))
    plan = cont.plan(scenario, dims, free=FREE)
    assert plan.success and plan.best.total_force <= discrete.best.total_force * (1 + 1e-9)
    assert_within_limits(problem, plan.best.result.point)
    p = plan.best.geometry.points + scenario.centroid  # shape frame
    np.testing.assert_allclose((p[:, 0] / SEMI[0]) ** 2 + (p[:, 1] / SEMI[1]) ** 2, 1.0,
                               atol=1e-9)  # fmt: skip


def test_f_min_above_f_max_is_reported_not_raised():
    problem = _problem(f_min=60.0, f_max=50.0)
    scenario = ObjectScenario.from_shape("ellipse", Ellipse(*SEMI), POSE, density=950.0,
                                         thickness=0.06, gravity=(0.0, -9.81))  # fmt: skip
    plan = Planner(_nlp(problem), PlanOptions(samples=8)).plan(
        scenario, problem.model.topology.dimension_nominal, free=FREE
    )
    assert not plan.success and plan.best is None
    assert "f_min > f_max" in plan.reason
    assert plan.n_solves == 0


def test_friction_too_small_for_the_load_is_reported_not_raised():
    # a disc (normals through the centre) under a 1 N·m moment: only friction can
    # balance it, and μ f_max r = 0.01 · 50 · 0.1 · 2 contacts = 0.1 N·m < 1 N·m
    law = HertzWalton(G=0.5e6, nu=0.47, mu=0.01, b_n=100.0, b_t=100.0)
    problem = _problem(law=law)
    scenario = ObjectScenario.from_shape("disc", Circle(0.1), POSE, mass=1.0, thickness=0.05,
                                         wrench=(0.0, 0.0, 1.0))  # fmt: skip
    for pre in (True, False):
        plan = Planner(_nlp(problem), PlanOptions(samples=8, preselect=pre)).plan(
            scenario, problem.model.topology.dimension_nominal, free=FREE
        )
        assert not plan.success
        assert "friction cones" in plan.reason
        assert plan.n_solves == 0


def test_a_gripper_that_cannot_reach_the_object_is_reported_not_raised(setup):
    problem, nlp, scenario = setup
    topo = problem.model.topology
    dims = topo.dimension_vector(link1_length=0.1, link2_length=0.1, pad1_along=0.05,
                                 pad2_along=0.05, base_x=0.3, base_y=-0.3)  # fmt: skip
    for pre, why in ((False, "Unreachable"), (True, "cannot place pads")):
        plan = Planner(nlp, PlanOptions(samples=8, preselect=pre)).plan(scenario, dims)
        assert not plan.success
        assert why in plan.reason
        assert plan.n_solves == 0


@pytest.mark.slow
def test_bound_pruning_keeps_the_best_grasp_of_every_force_feasible_combination(setup):
    problem, nlp, scenario = setup
    dims = problem.model.topology.dimension_nominal
    planner = Planner(nlp, PlanOptions(samples=12))
    plan = planner.plan(scenario, dims, free=FREE)
    cands = planner.candidates(scenario, dims, free=FREE)
    assert plan.success and np.sum(plan.status == "Pruned_By_Bound") > 0
    # every force-feasible combination through the same public steps, none pruned
    found = {step.row: float(np.sum(step.result.f_n**2 + step.result.f_t**2))
             for step in planner.evaluate(scenario, cands, cands.order)
             if step.result is not None and step.result.success}  # fmt: skip
    assert found and plan.best.combination == min(found, key=found.get)
    np.testing.assert_allclose(plan.best.total_force, min(found.values()), rtol=1e-9)
    # the force stage's bound is below every verified grasp it bounds (up to IPOPT's
    # constraint tolerance: f_n may sit 5e-7 N under f_min; the planner's bound_tol is 1e-6)
    assert all(cands.forces.objective[j] <= f * (1 + 1e-6) for j, f in found.items())
