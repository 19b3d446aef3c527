"""Tests of codesign.synthesis (Algorithm 6.1) against independent references.

A tiny study (whole_arm_2r, the paper's ellipse, 8 boundary samples, 2 cells on
link 1) is run once; the tests recount its coverage from the feasibility matrix,
re-check the refined design from the model (equilibrium, limits, eigenvalues,
criterion) and re-run it with another chunking.
"""

from __future__ import annotations

import itertools
from dataclasses import replace

import harness as H
import numpy as np
import pytest

import gripper_topologies
from codesign.contact import HertzWalton, rubber_like
from codesign.model import GraspModel
from codesign.nlp import NLPOptions, SolvePolicy
from codesign.objects import Circle, Ellipse
from codesign.scenario import ObjectScenario, enumerate_combinations
from codesign.stability import criterion
from codesign.synthesis import SynthesisSpec, intersect, run_synthesis

POSE = (0.02, 0.17, 0.0)  # the whole-arm paper's object pose [m, m, rad]


def _ellipse():
    return ObjectScenario.from_shape("ellipse", Ellipse(0.12, 0.08), POSE, density=950.0,
                                     thickness=0.06, gravity=(0.0, -9.81))  # fmt: skip


def _spec(**changes):
    topo = gripper_topologies.load("whole_arm_2r")
    cells = [1] * topo.n_dims
    cells[topo.dimension_index("link1_length")] = 2
    spec = SynthesisSpec(
        topo, rubber_like(), (_ellipse(),), f_min=1.0, f_max=50.0,
        gain_lower=(0.0, -1e4, 0.0, -100.0), gain_upper=(1e4, 1e4, 100.0, 100.0),
        friction_margin=0.8, clearance=0.01,
        options=NLPOptions(stability="criterion", omega0=900.0, ipopt=(("max_iter", 150),)),
        cells=tuple(cells), samples=8, chunk_size=3, policy=SolvePolicy(max_iter=(150, 150)),
        refine_per_object=2,
    )  # fmt: skip
    return replace(spec, **changes)


@pytest.fixture(scope="module")
def study():
    calls = []
    result = run_synthesis(
        _spec(), progress=lambda stage, done, total: calls.append((stage, done, total))
    )
    return result, calls


@pytest.mark.slow
def test_best_cell_and_coverage_match_a_count_from_the_matrix(study):
    result, _ = study
    st = result.studies[0]
    m, n_cells = st.feasible.shape
    counts = [sum(bool(st.feasible[j, c]) for j in range(m)) for c in range(n_cells)]
    samples = [{int(i) for j in range(m) if st.feasible[j, c] for i in st.combinations.indices[j]}
               for c in range(n_cells)]  # fmt: skip
    margins = [max((st.margin[j, c] for j in range(m) if st.feasible[j, c]), default=-np.inf)
               for c in range(n_cells)]  # fmt: skip
    assert max(counts) > 0
    best = max(range(n_cells), key=lambda c: (counts[c], margins[c]))
    assert result.best_cell == best
    np.testing.assert_array_equal(result.intersection.count[0], counts)
    np.testing.assert_allclose(result.intersection.coverage[0], [len(s) / 8 for s in samples])
    assert result.success


@pytest.mark.slow
def test_feasible_entries_lie_in_their_cell_and_are_stable(study):
    result, _ = study
    st = result.studies[0]
    for j, c in zip(*np.nonzero(st.feasible), strict=True):
        assert np.all(st.dims[j, c] >= result.cells_lower[c] - 1e-9)
        assert np.all(st.dims[j, c] <= result.cells_upper[c] + 1e-9)
        assert st.margin[j, c] > 0 and st.decay_rate[j, c] > 0
        assert st.status[j, c] in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    # combinations rejected before the NLP are never feasible and say why
    rejected = ~st.forces.feasible
    assert not np.any(st.feasible[rejected])
    assert all(msg for msg in st.message[rejected, 0])


@pytest.mark.slow
def test_refined_design_is_feasible_for_every_scenario_it_claims(study):
    result, _ = study
    spec, refined = result.spec, result.refined
    assert refined is not None and refined.success and refined.scenarios
    lo, hi = result.cells_lower[result.best_cell], result.cells_upper[result.best_cell]
    assert np.all(refined.dims >= lo - 1e-9) and np.all(refined.dims <= hi + 1e-9)
    grasp_model = GraspModel(spec.topology, spec.contact_law, spec.controller)  # a fresh model
    law = spec.contact_law
    for sc in refined.scenarios:
        point = sc.point
        np.testing.assert_allclose(point.dims, refined.dims, rtol=0, atol=1e-12)
        eq = grasp_model.equilibrium(point)
        lin = grasp_model.linearize(point)
        c = eq.contacts
        assert np.max(np.abs(eq.object_residual)) < 1e-5
        assert np.all(c.dn > 0) and np.all(c.f_n >= spec.f_min * (1 - 1e-6))
        assert np.all(np.hypot(c.f_n, c.f_t) <= spec.f_max * (1 + 1e-6))
        assert np.all(np.abs(c.f_t) <= law.mu * c.f_n)
        assert np.all(np.abs(eq.tau_star) <= grasp_model.topology.torque_limits)
        crit = criterion(lin.D, lin.Kp, lin.Kd)
        assert bool(crit.certified)
        np.testing.assert_allclose(sc.margin, float(crit.margin), rtol=1e-9)
        assert np.max(np.linalg.eigvals(lin.A).real) < 0
        assert sc.simulation == "decays"


@pytest.mark.slow
def test_matrices_do_not_depend_on_the_chunking(study):
    result, calls = study
    other = run_synthesis(_spec(chunk_size=1, refine=False))
    a, b = result.studies[0], other.studies[0]
    for name in ("feasible", "status", "margin", "decay_rate", "iterations", "dims"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    solve = [(done, total) for stage, done, total in calls if stage == "solve"]
    assert solve[0][0] == 0 and solve[-1][0] == solve[-1][1] == result.n_solves
    assert all(b[0] >= a[0] for a, b in itertools.pairwise(solve))  # never rewinds
    assert [c for c in calls if c[0] == "refine"] == [("refine", 0, 1), ("refine", 1, 1)]


def test_ordered_enumeration_counts_permutations_and_unordered_counts_sets():
    boundary = Ellipse(0.12, 0.08).sample(7)
    ordered = enumerate_combinations(boundary, 2)
    unordered = enumerate_combinations(boundary, 2, ordered=False)
    assert len(ordered) == 7 * 6 and len(unordered) == 7 * 6 // 2
    pairs = {tuple(r) for r in ordered.indices.tolist()}
    assert (1, 4) in pairs and (4, 1) in pairs
    assert all(a != b for a, b in pairs)


def test_intersection_takes_cells_feasible_for_every_object():
    # object 0 likes cells 0 and 1, object 1 only cells 1 and 2: only cell 1 is common
    f0 = np.array([[1, 1, 0], [1, 0, 0], [1, 1, 0]], bool)
    f1 = np.array([[0, 1, 1], [0, 0, 1]], bool)
    idx0, idx1 = np.array([[0, 1], [1, 2], [2, 3]]), np.array([[0, 1], [2, 3]])
    margin = [np.full(f0.shape, 0.5), np.full(f1.shape, 0.5)]
    inter = intersect([f0, f1], [idx0, idx1], [4, 4], margin)
    np.testing.assert_array_equal(inter.common, [False, True, False])
    assert inter.best_cell == 1
    np.testing.assert_array_equal(inter.count, [[3, 2, 0], [0, 1, 2]])
    np.testing.assert_allclose(inter.coverage, [[1.0, 1.0, 0.0], [0.0, 0.5, 1.0]])
    none = intersect([f0[:, [0]], f1[:, [0]]], [idx0, idx1], [4, 4], [m[:, [0]] for m in margin])
    assert none.best_cell == -1 and "object(s) [1]" in none.reason


def test_f_min_above_f_max_is_reported_not_raised():
    result = run_synthesis(_spec(f_min=60.0, samples=6, refine=False))
    assert not result.success and result.best_cell == -1
    assert "f_min > f_max" in result.message
    assert result.n_solves == 0


def test_friction_too_small_for_the_load_is_reported_not_raised():
    law = HertzWalton(G=0.5e6, nu=0.47, mu=0.01, b_n=100.0, b_t=100.0)
    disc = ObjectScenario.from_shape("disc", Circle(0.1), POSE, mass=1.0, thickness=0.05,
                                     wrench=(0.0, 0.0, 1.0))  # fmt: skip
    for pre in (True, False):
        result = run_synthesis(_spec(contact_law=law, scenarios=(disc,), samples=6,
                                     preselect=pre, refine=False))  # fmt: skip
        assert not result.success
        assert "friction cones" in result.message
        assert result.n_solves == 0


def test_dimension_bounds_that_cannot_reach_the_object_are_reported_not_raised():
    topo = gripper_topologies.load("whole_arm_2r")
    far = topo.dimension_vector(link1_length=0.1, link2_length=0.1, pad1_along=0.05,
                                pad2_along=0.05, base_x=0.3, base_y=-0.3)  # fmt: skip
    result = run_synthesis(_spec(dims_lower=tuple(far), dims_upper=tuple(far),
                                 cells=None, samples=6, refine=False))  # fmt: skip
    assert not result.success and result.best_cell == -1
    assert "Unreachable" in result.message
    st = result.studies[0]
    assert np.all(st.iterations == 0)  # no NLP was solved


def test_refinement_margin_rows_have_finite_derivatives_where_the_quotient_has_none():
    # the demo's log had "refine:nlp_jac_g failed: NaN detected" at (row 133, col 66):
    # scenario 1's margin row and its α̂. A start outside the certified region clips α̂
    # to its bound 0, where m = 1 − e/α̂ is 0/0; the guarded margin 1 − e/max(α̂, ε)
    # must be finite there, its derivatives agree with central differences.
    import casadi as ca

    from codesign.model import ContactGeometry
    from codesign.synthesis import prepare, solvers_for
    from codesign.synthesis._refine import _margin_problem

    spec = _spec()
    solvers, mnlp = solvers_for(spec), solvers_for(spec).margin_nlp
    (_, boundary, outline, combos, fs), scen = prepare(spec)[0], spec.scenarios[0]
    combs = [scen.combination(ContactGeometry.from_boundary(boundary, combos.indices[j]),
                              outline, fs.dn[j], fs.slopes[j])
             for j in np.flatnonzero(fs.feasible)[:2]]  # fmt: skip
    lower, upper = spec.cell_bounds()
    prob = _margin_problem(spec, solvers, combs, [{}, {}], lower[0], upper[0], True)
    n, n_g = mnlp.n_x, len(mnlp.g_names)
    col = n + mnlp.layout.block.start  # α̂ of scenario 1 (α̂, β̂, ĝ, d̂ lead the block)
    rows = [n_g, 2 * n_g + 1]  # the margin rows: after each scenario's own constraints
    assert prob.lbx[col] == 0.0 and prob.g.numel() > rows[1]
    x = prob.x0.copy()
    x[col], x[-1] = 0.0, -1.0  # where such a start puts α̂, and its t0 (margin −inf, clipped)
    x[col + 2] = max(x[col + 2], 0.1)  # ĝ > 0: e > 0
    # the unguarded quotient, written here from the variables, has no finite derivative
    a, b, gh, dh = (prob.x[col + i] for i in range(4))
    quotient = 1 - (gh**2 + gh * b * dh) / a
    old = ca.Function("quotient_grad", [prob.x], [ca.jacobian(quotient, prob.x)])(x).full()
    assert not np.all(np.isfinite(old))
    jac = ca.Function("refine_jac_g", [prob.x], [ca.jacobian(prob.g, prob.x)])(x).full()
    assert np.all(np.isfinite(jac))
    g = ca.Function("refine_g", [prob.x], [prob.g])
    h = 1e-9  # below ε = 1e-8: the central differences in α̂ stay on one side of the guard
    fd = np.empty((prob.g.numel(), x.size))
    for i in range(x.size):
        step = np.zeros(x.size)
        step[i] = h
        fd[:, i] = (g(x + step).full() - g(x - step).full()).ravel() / (2 * h)
    for r in rows:
        np.testing.assert_allclose(jac[r], fd[r], rtol=1e-5, atol=1e-6 * np.abs(jac[r]).max())
    np.testing.assert_allclose(jac[:, col], fd[:, col], rtol=1e-5, atol=1e-5)
    assert np.any(jac[rows[1], n : 2 * n] != 0.0) and jac[rows[1], -1] == 1.0  # ∂/∂t = 1


@pytest.mark.slow
def test_refinement_on_a_pool_tries_combinations_in_parallel_with_the_serial_outcome(study):
    from codesign.parallel import make_executor
    from codesign.synthesis import refine

    result, _ = study
    spec = replace(result.spec, refine_per_object=3)  # 2 further combinations: one a worker
    serial = refine(spec, result.studies, result.best_cell, on_log=lambda _text: None)
    with make_executor(workers=2) as pool:
        parallel = refine(spec, result.studies, result.best_cell, executor=pool,
                          on_log=lambda _text: None)  # fmt: skip
    assert len(serial.scenarios) + serial.message.count("(") >= 2  # something to try
    for name in ("method", "status", "message", "success", "iterations", "worst_margin"):
        assert getattr(parallel, name) == getattr(serial, name), name
    np.testing.assert_array_equal(parallel.dims, serial.dims)
    assert [(c.scenario, c.combination) for c in parallel.scenarios] == [
        (c.scenario, c.combination) for c in serial.scenarios]  # fmt: skip
    for a, b in zip(parallel.scenarios, serial.scenarios, strict=True):
        np.testing.assert_array_equal(a.point.q, b.point.q)
        np.testing.assert_array_equal(a.gains, b.gains)
        assert a.margin == b.margin


@pytest.mark.slow  # its module fixture runs the synthesis
def test_a_stop_request_ends_the_refinement_inside_its_ipopt_solve(study, monkeypatch):
    from codesign._runtime import interrupt as _interrupt
    from codesign.errors import RunInterrupted
    from codesign.nlp import IterationGuard
    from codesign.synthesis import refine

    result, _ = study
    calls, original = [], IterationGuard.eval

    def eval_and_request(self, arg):  # as a signal handler would, at IPOPT's 3rd iteration
        calls.append(self.iteration)
        if len(calls) == 3:
            _interrupt.request(15)
        return original(self, arg)

    monkeypatch.setattr(IterationGuard, "eval", eval_and_request)
    try:
        with pytest.raises(RunInterrupted) as info:
            refine(result.spec, result.studies, result.best_cell, on_log=lambda _text: None)
    finally:
        _interrupt.clear()
    assert info.value.signum == 15 and len(calls) == 3  # IPOPT stopped where it was asked
    assert result.refined.iterations > 3  # the uninterrupted refinement ran longer


@pytest.mark.slow
@pytest.mark.xdist_group("synthesis_starts")  # the module's longest test: a worker of its own
def test_refined_design_is_the_same_from_every_feasible_start(study):
    # the refinement's optimum is a point, not a plateau: started from the feasible
    # solutions of other objectives (other dimensions, gains, squeeze), it returns
    # the same design (the run's own start is the first). Two other objectives here,
    # the smallest gripper and the least torque: both re-solve the rows the refinement
    # starts from (the largest margin fails on both, so it would be no other start);
    # `python -m benchmarks refine` checks more objectives on the demo study
    from codesign.synthesis import refine

    result, _ = study
    base = result.refined
    assert base.success and base.method.startswith("multi-scenario")
    scale = np.maximum(np.abs(result.spec.gain_lower), np.abs(result.spec.gain_upper))
    starts = 1
    for objective in ("min_size", "min_torque"):
        tables, replaced = H.restarted(result, objective)
        if not replaced:
            continue
        starts += 1
        assert any(
            not np.allclose(a.dims, b.dims) for a, b in zip(tables, result.studies, strict=True)
        )
        other = refine(result.spec, tables, result.best_cell, simulate=False,
                       on_log=lambda _text: None)  # fmt: skip
        assert other.method == base.method, objective
        np.testing.assert_allclose(other.dims, base.dims, rtol=1e-5, atol=1e-9,
                                   err_msg=objective)  # fmt: skip
        np.testing.assert_allclose(other.scenarios[0].gains / scale,
                                   base.scenarios[0].gains / scale, atol=1e-4,
                                   err_msg=objective)  # fmt: skip
    assert starts == 3  # the claim rests on several independent starts


@pytest.mark.slow  # its module fixture runs the synthesis
def test_refined_design_states_its_objective_and_what_decides_it(study):
    from codesign.synthesis._refine import OBJECTIVE

    result, _ = study
    assert result.refined.objective == OBJECTIVE
    assert result.refined.active and "margin" in result.refined.active[0]
