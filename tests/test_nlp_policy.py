"""Tests of codesign.nlp's attempt policy: iteration limits, the stall rule, stop requests
and the geometry screen."""

from __future__ import annotations

import signal
from dataclasses import replace

import casadi as ca
import numpy as np
import pytest
from problems import whole_arm_ellipse

from codesign._runtime import interrupt as _interrupt
from codesign.errors import ModelError, RunInterrupted
from codesign.nlp import (
    STATUS_ITERATION_LIMIT,
    IterationGuard,
    NLPOptions,
    SolvePolicy,
    build_nlp,
)
from codesign.nlp._policy import STATUS_STALLED

OPTIONS = NLPOptions(stability="criterion", omega0=900.0)


@pytest.fixture(scope="module")
def whole_arm():
    _, problem, comb = whole_arm_ellipse()
    return problem, comb, build_nlp(problem, OPTIONS)


def test_an_attempt_limit_stops_at_the_iterate_ipopts_own_max_iter_stops_at(whole_arm):
    problem, comb, nlp = whole_arm
    guarded = nlp.solve(comb, max_iter=3)
    own = build_nlp(problem, replace(OPTIONS, ipopt=(("max_iter", 3),))).solve(comb)
    assert own.status == STATUS_ITERATION_LIMIT  # IPOPT's own limit, an independent stop
    assert guarded.status == STATUS_ITERATION_LIMIT and not guarded.success
    assert guarded.iterations == own.iterations == 3
    np.testing.assert_allclose(guarded.dims, own.dims, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(guarded.gains, own.gains, rtol=1e-12, atol=1e-12)


def test_an_attempt_limit_counts_every_iteration_ipopt_reports(whole_arm):
    _, comb, nlp = whole_arm
    result = nlp.solve(comb, max_iter=7)
    # CasADi's own record of the iterations (one entry per IPOPT callback, the start too)
    history = nlp.solver.stats()["iterations"]["inf_pr"]
    assert result.status == STATUS_ITERATION_LIMIT and len(history) == 7 + 1
    assert result.iterations <= 7  # IPOPT's count leaves out restoration-phase steps


def test_a_solve_within_its_limit_is_the_unguarded_solve(whole_arm):
    _, comb, nlp = whole_arm
    free, limited = nlp.solve(comb), nlp.solve(comb, max_iter=10_000, stall=SolvePolicy())
    assert free.success and limited.success
    assert free.iterations == limited.iterations
    np.testing.assert_array_equal(free.dims, limited.dims)


def _feed(guard: IterationGuard, violations) -> list[int]:
    """Call the guard as IPOPT would, with g = violation above a bound of 0; the stops."""
    zeros = np.zeros(1)
    out = []
    for v in violations:
        arg = {"x": zeros, "f": zeros, "g": np.array([v]), "lam_x": zeros, "lam_g": zeros,
               "p": zeros, "lam_p": zeros}  # fmt: skip
        out.append(guard.eval([arg[name] for name in ca.nlpsol_out()])[0])
    return out


def test_stall_rule_stops_a_plateau_after_its_window_and_never_a_steady_decrease():
    guard = IterationGuard("test_guard", 1, 1, 1)
    guard.arm(np.inf, [0.0], [0.0], window=10, factor=0.5, tol=1e-6)
    assert not any(_feed(guard, 0.7 ** np.arange(100)))  # halves every 2 iterations, to 1e-16
    guard.arm(np.inf, [0.0], [0.0], window=10, factor=0.5, tol=1e-6)
    stops = _feed(guard, np.r_[0.5 ** np.arange(5), np.full(30, 0.0625)])
    # the least violation is 0.0625 from iteration 4 on: no halving in 10 iterations at 14
    assert stops.index(1) == 14 and guard.reason == "stalled"
    guard.arm(np.inf, [0.0], [0.0], window=10, factor=0.5, tol=1e-6)
    assert not any(_feed(guard, np.full(100, 1e-7)))  # feasible enough: left to converge
    guard.arm(np.inf, [0.0], [0.0], window=10, factor=0.5, tol=1e-6)
    assert _feed(guard, [1.0, np.nan] + [1.0] * 20).index(1) == 10  # NaN is no progress


def test_an_iteration_limit_and_the_stall_rule_are_reported_as_their_own_statuses(whole_arm):
    _, comb, nlp = whole_arm
    # a window of 2 iterations that must each cut the violation 1000-fold stalls at once
    strict = SolvePolicy(stall_window=2, stall_factor=1e-3)
    assert nlp.solve(comb, stall=strict).status == STATUS_STALLED
    assert nlp.solve(comb, max_iter=3).status == STATUS_ITERATION_LIMIT


def test_a_stop_request_during_a_solve_ends_it_inside_ipopt_and_raises(whole_arm):
    _, comb, nlp = whole_arm
    full = nlp.solve(comb)
    previous = signal.signal(signal.SIGALRM, lambda *_: _interrupt.request(signal.SIGTERM))
    try:
        signal.setitimer(signal.ITIMER_REAL, 0.2 * full.solve_time)
        with pytest.raises(RunInterrupted) as info:
            nlp.solve(comb)
        assert info.value.signum == signal.SIGTERM
        assert 0 <= nlp.guard.iteration < full.iterations  # stopped inside IPOPT's loop
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
        _interrupt.clear()
    assert nlp.solve(comb).success  # a cleared request leaves later solves alone


def test_screen_rejects_a_grasp_whose_fixed_base_sits_inside_the_clearance(whole_arm):
    problem, comb, nlp = whole_arm
    topo = problem.model.topology
    lo, hi = topo.dimension_lower.copy(), topo.dimension_upper.copy()
    for name in ("base_x", "base_y"):  # joint 1 at the world origin, as in the demo study
        lo[topo.dimension_index(name)] = hi[topo.dimension_index(name)] = 0.0
    # closed form: link 1 starts at the origin, whose largest signed distance to the
    # object's support lines (the clearance test's measure) is ~9 cm
    rot = np.array([[np.cos(comb.pose[2]), -np.sin(comb.pose[2])],
                    [np.sin(comb.pose[2]), np.cos(comb.pose[2])]])  # fmt: skip
    b = comb.pose[:2] + comb.outline_points @ rot.T
    n = comb.outline_normals @ rot.T
    origin_distance = float(np.max(np.sum(n * (0.0 - b), axis=1)))
    assert 0.0 < origin_distance < 0.1
    far = build_nlp(replace(problem, clearance=0.3), OPTIONS)  # 30 cm: impossible
    screen = far.screen(comb, lo, hi)
    assert screen.status == "Infeasible_Problem_Detected" and screen.iterations < 100
    assert not far.solve(comb, lo, hi, max_iter=3000).success
    # and the screen passes the feasible grasp, whose full solve succeeds
    assert nlp.screen(comb, lo, hi).success and nlp.solve(comb, lo, hi).success


def test_policy_rejects_nonsense_with_a_model_error():
    for bad in ({"max_iter": ()}, {"max_iter": (0,)}, {"stall_window": -1},
                {"stall_factor": 0.0}, {"stall_factor": 1.5}, {"screen_iter": 0}):  # fmt: skip
        with pytest.raises(ModelError):
            SolvePolicy(**bad)
    policy = SolvePolicy(max_iter=(200, 100))
    assert policy.attempts == 2 and policy.retries(STATUS_STALLED)
    assert not policy.retries("Infeasible_Problem_Detected")
    assert SolvePolicy.single(3000).attempts == 1 and not SolvePolicy.single(3000).screen
