"""Tests of codesign.planning's warm re-plan (Replanner) against cold plans.

The independent reference is a fresh cold :meth:`Planner.plan` of the changed
scenario (its own planner, no state shared with the re-planner): a warm re-plan
after a small change must return its grasp and solution, and a change that
invalidates the grasp must fall back to exactly it. Limits are re-checked from
the model (:func:`problems.assert_within_limits`).
"""

from __future__ import annotations

import signal
from dataclasses import replace

import numpy as np
import pytest
from problems import assert_within_limits

import gripper_topologies
from codesign._runtime import interrupt as _interrupt
from codesign.contact import rubber_like
from codesign.errors import ModelError, RunInterrupted
from codesign.model import GraspModel
from codesign.nlp import GraspProblem, NLPOptions, build_nlp
from codesign.objects import Ellipse
from codesign.planning import Planner, PlanOptions, Replanner
from codesign.scenario import ObjectScenario

FREE = ("base_x", "base_y")
SAMPLES = 12


@pytest.fixture(scope="module")
def setup():
    model = GraspModel(gripper_topologies.load("whole_arm_2r"), rubber_like(), "scalar")
    problem = GraspProblem(model, f_min=1.0, f_max=50.0, gain_lower=[0, -1e4, 0, -100],
                           gain_upper=[1e4, 1e4, 100, 100], friction_margin=0.8,
                           clearance=0.01)  # fmt: skip
    nlp = build_nlp(problem, NLPOptions(stability="criterion", omega0=900.0,
                                        ipopt=(("max_iter", 100),)))  # fmt: skip
    scenario = ObjectScenario.from_shape("ellipse", Ellipse(0.12, 0.08), [0.02, 0.17, 0.0],
                                         density=950.0, thickness=0.06,
                                         gravity=(0.0, -9.81))  # fmt: skip
    dims = model.topology.dimension_nominal
    return problem, nlp, scenario, dims


def _replanner(setup, guard=False):
    _problem, nlp, scenario, dims = setup
    replanner = Replanner(Planner(nlp, PlanOptions(samples=SAMPLES)), guard=guard)
    first = replanner.plan(scenario, dims, free=FREE)
    assert first.plan.success and first.state is not None and not first.warm
    return replanner, first.plan


def _cold(setup, scenario):
    _problem, nlp, _, dims = setup
    return Planner(nlp, PlanOptions(samples=SAMPLES)).plan(scenario, dims, free=FREE)


def _assert_same_grasp(replanned, cold):
    assert replanned.success and cold.success
    assert replanned.best.combination == cold.best.combination
    np.testing.assert_allclose(replanned.best.total_force, cold.best.total_force, rtol=1e-6)
    a, b = replanned.best.result, cold.best.result
    np.testing.assert_allclose(a.q_g, b.q_g, rtol=0, atol=1e-6)
    np.testing.assert_allclose(a.dims, b.dims, rtol=0, atol=1e-7)
    np.testing.assert_allclose(a.f_n, b.f_n, rtol=1e-5)


def test_a_small_pose_change_keeps_the_grasp_of_the_cold_plan_in_fewer_iterations(setup):
    problem, _, scenario, _ = setup
    replanner, _ = _replanner(setup)
    moved = replace(scenario, pose=scenario.pose + np.array([1e-3, 0.0, 0.0]))
    out = replanner.replan(moved)
    cold = _cold(setup, moved)
    assert out.warm and out.reason == "" and out.plan.n_solves == 1 and out.plan.n_reach == 0
    _assert_same_grasp(out.plan, cold)
    assert_within_limits(problem, out.plan.best.result.point)
    np.testing.assert_allclose(out.plan.best.result.point.q[:3], moved.pose)  # the new pose
    assert out.warm_iterations < cold.best.result.iterations
    assert out.state.scenario is moved  # the next re-plan starts here


def test_successive_small_changes_of_pose_and_load_track_the_cold_plans(setup):
    _, _, scenario, _ = setup
    replanner, _ = _replanner(setup)
    pose, wrench = scenario.pose.copy(), np.zeros(3)
    for step in range(3):
        pose = pose + np.array([0.0, 5e-4, 0.004])
        wrench = wrench + np.array([0.0, -0.3, 0.0])  # a growing downward push [N]
        moved = replace(scenario, pose=pose, wrench=wrench)
        out = replanner.replan(moved)
        assert out.warm, (step, out.reason)
        _assert_same_grasp(out.plan, _cold(setup, moved))


def test_a_change_that_invalidates_the_grasp_falls_back_to_the_cold_plan(setup):
    _problem, _, scenario, _ = setup
    replanner, first = _replanner(setup)
    upside_down = replace(scenario, pose=scenario.pose + np.array([0.0, 0.0, np.pi]))
    out = replanner.replan(upside_down)
    cold = _cold(setup, upside_down)
    assert not out.warm and "warm solve failed" in out.reason and out.warm_iterations > 0
    _assert_same_grasp(out.plan, cold)
    assert out.plan.best.combination != first.best.combination  # the grasp did change
    np.testing.assert_array_equal(out.plan.status, cold.status)
    assert out.state is not None and out.state.grasp.combination == cold.best.combination


def test_the_guard_replans_cold_when_a_load_change_reorders_the_ranking(setup):
    _, _, scenario, _ = setup
    twisted = replace(scenario, wrench=np.array([0.0, 0.0, 0.5]))  # a 0.5 N·m moment
    cold = _cold(setup, twisted)
    local = _replanner(setup)[0].replan(twisted)
    # without the guard the re-plan keeps its (still feasible) grasp although
    # the cold plan finds a better one: the warm re-plan is local
    assert local.warm and local.plan.best.combination != cold.best.combination
    assert local.plan.best.total_force > cold.best.total_force
    guarded = _replanner(setup, guard=True)[0].replan(twisted)
    assert not guarded.warm and "force lower bound" in guarded.reason
    _assert_same_grasp(guarded.plan, cold)


def test_the_guard_keeps_the_warm_grasp_after_a_small_pose_change(setup):
    _, _, scenario, _ = setup
    replanner, _ = _replanner(setup, guard=True)
    out = replanner.replan(replace(scenario, pose=scenario.pose + np.array([5e-4, 0.0, 0.0])))
    assert out.warm, out.reason


def test_another_object_is_planned_cold(setup):
    _, _, scenario, _ = setup
    replanner, _ = _replanner(setup)
    heavier = replace(scenario, mass=scenario.mass * 1.05)
    out = replanner.replan(heavier)
    assert not out.warm and "object changed" in out.reason
    _assert_same_grasp(out.plan, _cold(setup, heavier))


def test_replan_before_any_plan_and_staged_planning_are_refused(setup):
    _, nlp, scenario, _ = setup
    with pytest.raises(ModelError, match="call plan"):
        Replanner(Planner(nlp, PlanOptions(samples=SAMPLES))).replan(scenario)
    with pytest.raises(ModelError, match="staged"):
        Replanner(Planner(nlp, PlanOptions(samples=SAMPLES, staged=True)))


@pytest.mark.parametrize(
    ("dpose", "dwrench"),
    [((1e-4, 0.0, 0.0), (0.0, 0.0, 0.0)), ((0.0, 0.0, 0.0), (0.0, -0.1, 0.0))],
    ids=["pose x +0.1 mm", "load y -0.1 N"],
)
def test_the_benchmarks_small_steps_keep_the_cold_plans_grasp_certified(setup, dpose, dwrench):
    problem, _, scenario, _ = setup
    replanner, _ = _replanner(setup)
    moved = replace(scenario, pose=scenario.pose + np.array(dpose),
                    wrench=scenario.wrench + np.array(dwrench))  # fmt: skip
    out = replanner.replan(moved)
    assert out.warm, out.reason
    _assert_same_grasp(out.plan, _cold(setup, moved))
    record = out.plan.best.result.verification  # re-verified from the model
    assert record.ok and record.certified and record.margin >= 0
    assert_within_limits(problem, record.point)
    again = replanner.replan(moved)  # the constant arrays of the warm plan are shared
    assert again.warm and again.plan.status is out.plan.status
    assert out.plan.status[out.plan.best.combination] == out.plan.best.result.status


def test_a_stop_request_ends_a_replan_and_keeps_its_state(setup):
    _, _, scenario, _ = setup
    replanner, _ = _replanner(setup)
    state = replanner.state
    moved = replace(scenario, pose=scenario.pose + np.array([1e-4, 0.0, 0.0]))
    try:
        _interrupt.request(signal.SIGINT)
        with pytest.raises(RunInterrupted):
            replanner.replan(moved)
    finally:
        _interrupt.clear()
    assert replanner.state is state  # nothing truncated was kept
    assert replanner.replan(moved).warm
