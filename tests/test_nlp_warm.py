"""Tests of codesign.nlp's warm starts (WarmSolver) against cold solves of the same NLP.

The reference is the ordinary cold :meth:`CodesignNLP.solve` of the changed
combination: a warm solve must land on the same optimum, in fewer iterations.
"""

from __future__ import annotations

import signal
from dataclasses import replace

import numpy as np
import pytest
from problems import assert_within_limits, whole_arm_ellipse

from codesign._runtime import interrupt as _interrupt
from codesign.errors import ModelError, RunInterrupted
from codesign.nlp import (
    NLPOptions,
    PrimalDual,
    WarmSolve,
    WarmSolver,
    build_nlp,
    warm_solver,
)


@pytest.fixture(scope="module")
def setup():
    model, problem, comb = whole_arm_ellipse()
    nlp = build_nlp(problem, NLPOptions(stability="criterion", omega0=900.0,
                                        ipopt=(("max_iter", 200),)))  # fmt: skip
    topo = model.topology
    lo, hi = topo.dimension_nominal.copy(), topo.dimension_nominal.copy()
    for name in ("base_x", "base_y"):  # a given gripper on a free base (Algorithm 6.2)
        i = topo.dimension_index(name)
        lo[i], hi[i] = topo.dimension_lower[i], topo.dimension_upper[i]
    first = warm_solver(nlp).solve(comb, lo, hi)
    assert first.result.success, "the set-up's cold solve fails: the test set-up is wrong"
    return problem, nlp, comb, lo, hi, first


def test_the_cold_solve_is_the_ordinary_solve_and_keeps_its_multipliers(setup):
    # the ordinary solve without its gain pin (NLPOptions.pin_gains): the warm solver
    # is the online path and keeps the gains IPOPT stopped at
    problem, nlp, comb, lo, hi, first = setup
    plain = build_nlp(problem, replace(nlp.options, pin_gains=False)).solve(comb, lo, hi)
    assert not first.warm and plain.iterations == first.result.iterations
    np.testing.assert_allclose(first.result.q_g, plain.q_g, rtol=0, atol=1e-12)
    np.testing.assert_allclose(first.result.gains, plain.gains, rtol=1e-12)
    assert first.solution.lam_g.shape == nlp._lbg.shape and np.any(first.solution.lam_g != 0)


def test_a_warm_solve_of_the_unchanged_problem_stops_at_its_own_solution(setup):
    _problem, nlp, comb, _lo, _hi, first = setup
    again = warm_solver(nlp).resolve(comb, first)
    assert again.warm and again.result.success
    assert again.result.iterations <= 3
    np.testing.assert_allclose(again.solution.x, first.solution.x, rtol=0, atol=1e-6)


def test_a_warm_solve_after_a_pose_change_equals_the_cold_solve_in_fewer_iterations(setup):
    problem, nlp, comb, lo, hi, first = setup
    moved = replace(comb, pose=comb.pose + np.array([1e-3, -5e-4, 0.005]))
    warm = warm_solver(nlp).resolve(moved, first)
    cold = nlp.solve(moved, lo, hi, dims0=first.result.dims, q_g0=first.result.q_g)
    assert warm.result.success and cold.success
    assert_within_limits(problem, warm.result.point)
    np.testing.assert_allclose(warm.result.objective, cold.objective, rtol=1e-6)
    np.testing.assert_allclose(warm.result.q_g, cold.q_g, rtol=0, atol=1e-5)
    np.testing.assert_allclose(warm.result.dims, cold.dims, rtol=0, atol=1e-6)
    assert warm.result.iterations < cold.iterations


def test_a_start_from_another_nlp_is_refused(setup):
    _problem, nlp, comb, _lo, _hi, first = setup
    wrong = PrimalDual(np.zeros(3), np.zeros(3), np.zeros(2))
    with pytest.raises(ModelError, match="not one of this NLP"):
        warm_solver(nlp).resolve(comb, WarmSolve(first.result, wrong, first.inputs, False))


class _RequestDuringSolve:
    """A solver stand-in: the real solve, with a stop request arriving while it runs."""

    def __init__(self, solver):
        self.solver, self.calls = solver, 0

    def __call__(self, **kwargs):
        self.calls += 1
        sol = self.solver(**kwargs)
        _interrupt.request(signal.SIGINT)  # as a signal handler would, mid-solve
        return sol

    def stats(self):
        return self.solver.stats()


def test_a_stop_request_ends_a_warm_solve_without_a_result(setup, monkeypatch):
    _problem, nlp, comb, _lo, _hi, first = setup
    warm = warm_solver(nlp)
    moved = replace(comb, pose=comb.pose + np.array([1e-4, 0.0, 0.0]))
    spy = _RequestDuringSolve(warm.solver)
    monkeypatch.setattr(warm, "solver", spy)
    try:
        _interrupt.request(signal.SIGINT)  # pending before the solve: no solve starts
        with pytest.raises(RunInterrupted, match="SIGINT"):
            warm.resolve(moved, first)
        assert spy.calls == 0
        _interrupt.clear()
        with pytest.raises(RunInterrupted, match="SIGINT"):  # arriving during the solve
            warm.resolve(moved, first)
        assert spy.calls == 1
    finally:
        _interrupt.clear()
    monkeypatch.undo()
    again = warm.resolve(moved, first)  # the request cleared: the same solve succeeds
    assert again.result.success


def test_the_warm_solver_solves_the_same_nlp_with_the_callback_or_without(setup):
    _problem, nlp, comb, _lo, _hi, first = setup
    moved = replace(comb, wrench=comb.wrench + np.array([0.0, -0.1, 0.0]))
    fast = warm_solver(nlp).resolve(moved, first)  # no callback, CSE, MUMPS unscaled
    guarded = WarmSolver(nlp, casadi=(("iteration_callback", nlp.guard),), ipopt=(
        ("mumps_scaling", 77), ("mumps_permuting_scaling", 7)))  # fmt: skip
    plain = guarded.resolve(moved, first)
    assert fast.result.success and plain.result.success and fast.result.verification.certified
    np.testing.assert_allclose(fast.solution.x, plain.solution.x, rtol=0, atol=1e-7)
    np.testing.assert_allclose(fast.result.objective, plain.result.objective, rtol=1e-9)


def test_warm_solver_options_must_be_name_value_pairs(setup):
    _problem, nlp, *_ = setup
    with pytest.raises(ValueError, match="name, value"):
        WarmSolver(nlp, ipopt=("mu_init",))
