"""Tests of Riedel et al.'s (2010) discrete cases on the three-finger study (Table 1 in the plane).

The reference is case E, :func:`codesign.planning.exhaustive_plan`: every ordered
triple through the force stage, the reach search and the NLP, none pruned. The
pruned searches of :class:`~codesign.planning.Planner` (case F: pre-selection and
the force bound; case G: first feasible) must agree with it, at a reduced number
of boundary samples so that E stays cheap. Case E on a pool of two workers (the
benchmark's) must give the in-process E's verdicts row by row.
"""

from __future__ import annotations

import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from codesign import forces
from codesign import study as study_io
from codesign.app.compose import plan_options, synthesis_spec
from codesign.objects import ExcludedSamplesWarning
from codesign.parallel import make_executor
from codesign.planning import PlanGrasp, Planner, _exhaustive, _stages, exhaustive_plan
from codesign.planning._stages import chunked_force_stage, rank_grasps
from codesign.scenario import CombinationSet, force_stage, total_force
from codesign.synthesis import build_solvers, solvers_for

STUDY = Path(__file__).resolve().parents[1] / "studies" / "table1_three_finger.toml"
SAMPLES = 5  # 60 ordered triples, none on a corner of the square (corners: 2·4 | N);
# 4 reach the NLP and 3 verify, so grasps compete


@pytest.fixture(scope="module")
def table1():
    study = study_io.load(STUDY)
    spec = synthesis_spec(study)
    solvers = solvers_for(spec)
    dims = np.array([d.nominal for d in study.gripper.dimensions])
    options = replace(plan_options(study), samples=SAMPLES)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExcludedSamplesWarning)  # the outline's corners
        exhaustive = exhaustive_plan(solvers.nlp, spec.scenarios[0], dims, options=options)
    return solvers.nlp, spec.scenarios[0], dims, options, exhaustive, spec


@pytest.mark.slow
def test_case_e_solves_every_force_feasible_reachable_triple_and_prunes_none(table1):
    _, _, _, _, e, _ = table1
    assert len(e.combinations) == SAMPLES * (SAMPLES - 1) * (SAMPLES - 2)
    assert e.success
    assert not np.any(np.isin(e.status, ["Pruned_By_Bound", "Not_Evaluated"]))
    solved = ~np.isin(e.status, ["Force_Infeasible", "Unreachable", "Collision"])
    assert e.n_solves >= solved.sum() > 1  # more than one grasp competes
    np.testing.assert_allclose(e.best.total_force, np.nanmin(e.total_force), rtol=0)
    assert len(e.ranking) == np.sum(np.isfinite(e.total_force))


@pytest.fixture(scope="module")
def case_f(table1):
    nlp, scenario, dims, options, _, _ = table1
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExcludedSamplesWarning)
        return Planner(nlp, replace(options, preselect=True)).plan(scenario, dims)


@pytest.mark.slow
def test_case_f_preselected_and_pruned_finds_the_exhaustive_best_grasp(table1, case_f):
    e, f = table1[4], case_f
    assert f.success
    np.testing.assert_array_equal(f.combinations[f.best.combination],
                                  e.combinations[e.best.combination])  # fmt: skip
    np.testing.assert_allclose(f.best.total_force, e.best.total_force, rtol=1e-6)
    assert f.n_solves < e.n_solves
    # whatever pre-selection rejected, the exhaustive search found no grasp there
    rejected = np.isin(f.status, ["Preselect_Rejected", "Unreachable", "Collision"])
    assert not np.any(np.isfinite(e.total_force[rejected]))


@pytest.mark.slow
def test_no_triple_pruned_by_its_force_bound_beats_the_best_grasp_exhaustively(table1, case_f):
    e, f, tol = table1[4], case_f, table1[3].bound_tol
    pruned = f.status == "Pruned_By_Bound"
    assert pruned.any()
    assert np.all(np.nan_to_num(e.total_force[pruned], nan=np.inf)
                  >= f.best.total_force * (1 - tol))  # fmt: skip
    # and the bound is a lower bound of every verified grasp
    found = np.isfinite(e.total_force)
    assert np.all(e.force_bound[found] <= e.total_force[found] * (1 + tol))


@pytest.mark.slow
def test_case_g_first_feasible_grasp_is_one_the_exhaustive_search_verified(table1):
    nlp, scenario, dims, options, e, _ = table1
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExcludedSamplesWarning)
        g = Planner(nlp, replace(options, first_feasible=True)).plan(scenario, dims)
    assert g.success and g.n_solves < e.n_solves
    row = g.best.combination
    assert np.isfinite(e.total_force[row])
    assert g.best.total_force >= e.best.total_force * (1 - 1e-6)


@pytest.mark.slow
def test_case_e_on_two_workers_gives_the_in_process_verdicts_and_best_grasp(table1, monkeypatch):
    # the workers get each triple's reach placements with it: the same NLP starts;
    # one triple per NLP unit and 16 rows per force-stage unit, so that both
    # workers share both stages
    nlp, scenario, dims, options, e, spec = table1
    monkeypatch.setattr(_exhaustive, "NLP_CHUNK", 1)
    monkeypatch.setattr(_stages, "FORCE_CHUNK", 16)
    with warnings.catch_warnings(), make_executor(2) as pool:
        warnings.simplefilter("ignore", ExcludedSamplesWarning)
        p = exhaustive_plan(nlp, scenario, dims, options=options, executor=pool,
                            setup=build_solvers, setup_args=(spec,))  # fmt: skip
    np.testing.assert_array_equal(p.status, e.status)
    np.testing.assert_array_equal(p.message, e.message)
    np.testing.assert_array_equal(p.force_bound, e.force_bound)
    np.testing.assert_allclose(p.total_force, e.total_force, rtol=1e-9)
    assert p.n_solves == e.n_solves
    assert p.best.combination == e.best.combination


@pytest.mark.slow
def test_exhaustive_plan_on_an_executor_needs_a_setup_that_builds_the_nlp(table1):
    nlp, scenario, dims, options, _, _ = table1
    with make_executor(1) as serial, pytest.raises(ValueError, match="setup"):
        exhaustive_plan(nlp, scenario, dims, options=options, executor=serial)


@pytest.mark.slow
def test_cone_certificate_rejects_exactly_what_the_cone_preselection_rejects(table1):
    # F tests the friction cones through the force stage's certificate: the same
    # rows as codesign.forces.preselect on every row the reach table keeps
    nlp, scenario, dims, options, _, _ = table1
    planner = Planner(nlp, replace(options, samples=12, preselect=True))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExcludedSamplesWarning)
        c = planner.candidates(scenario, dims)
    reached = ~np.isin(c.status, ["Unreachable", "Collision"])
    b, idx = c.boundary, c.indices[reached]
    sel = forces.preselect(b.points[idx], b.normals[idx], nlp.problem.friction_cone(),
                           scenario.body_wrench(), f_min=nlp.problem.f_min)  # fmt: skip
    rejected = c.status[reached] == "Preselect_Rejected"
    assert rejected.any() and not rejected.all()
    np.testing.assert_array_equal(rejected, ~np.asarray(sel.feasible))


@pytest.mark.slow
def test_force_stage_in_chunks_equals_the_force_stage_in_one_call(table1):
    nlp, scenario, _, _, e, _ = table1
    planner = Planner(nlp)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExcludedSamplesWarning)
        b, _ = planner._boundary(scenario, SAMPLES)
    idx = np.asarray(e.combinations)
    kept = np.arange(len(idx)) % 5 != 0  # some rows rejected beforehand
    combos = CombinationSet(idx, kept, tuple("feasible" if k else "rejected" for k in kept))
    radii = np.full(3, 0.01)
    whole = force_stage(b, combos, scenario, nlp.problem, radii)
    parts = chunked_force_stage(b, combos, scenario, nlp.problem, radii, chunk=7)
    for name in ("feasible", "status", "reason", "objective", "f_n", "f_t", "dn", "slopes"):
        np.testing.assert_array_equal(getattr(parts, name), getattr(whole, name), err_msg=name)


def _grasp(row, force):
    return PlanGrasp(row, np.zeros(3), None, force, force, None)


def test_near_tied_grasps_go_to_the_first_in_search_order_and_clear_winners_stay_first():
    order = np.array([4, 2, 9, 7])
    tied = [_grasp(9, 60.0), _grasp(2, 60.0 + 1e-7), _grasp(7, 61.0)]
    assert [g.combination for g in rank_grasps(tied, order, 1e-6)] == [2, 9, 7]
    clear = [_grasp(9, 59.0), _grasp(2, 60.0), _grasp(7, 61.0)]
    assert [g.combination for g in rank_grasps(clear, order, 1e-6)] == [9, 2, 7]
    assert rank_grasps([], order, 1e-6) == ()


@pytest.mark.slow
def test_case_e_without_pins_keeps_the_pinning_searchs_verdicts_forces_and_best_gains(table1):
    # the reference is the planner's own path, which pins every success's gains in
    # its solve: the same rows in the same order through Planner.evaluate
    nlp, scenario, dims, options, e, _ = table1
    planner = Planner(nlp, replace(options, preselect=False))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExcludedSamplesWarning)
        c = planner.candidates(scenario, dims)
    steps = {s.row: s for s in planner.evaluate(scenario, c, c.order)}
    assert sum(s.result is not None and s.result.success for s in steps.values()) > 1
    for row, step in steps.items():
        assert e.status[row] == step.status, row
        if step.result is not None and step.result.success:
            assert e.total_force[row] == total_force(step.result)
    ref = steps[e.best.combination].result
    pinned = e.best.result
    np.testing.assert_array_equal(pinned.gains, ref.gains)  # the best: pinned as the planner
    np.testing.assert_array_equal(pinned.q_g, ref.q_g)
    assert pinned.margin == ref.margin
    # the others keep IPOPT's gains: verified, and the same grasp as the pinned solve's
    others = [g for g in e.ranking[1:] if g.result.gains.tolist() != steps[g.combination]
              .result.gains.tolist()]  # fmt: skip
    assert others and all(g.result.success for g in e.ranking)
    for g in others:
        np.testing.assert_array_equal(g.result.q_g, steps[g.combination].result.q_g)


def test_frozen_text_is_numpys_string_conversion_of_the_same_values():
    rng = np.random.default_rng(3)
    words = np.array(["", "Unreachable", "pad 2 misses sample 13 by 4.2 mm", "Σ|F|² ≥ δn"],
                     dtype=object)  # fmt: skip
    for values in (words[rng.integers(0, 4, 500)], words[rng.integers(0, 4, (7, 5))],
                   np.array([], dtype=object), ("Solve_Succeeded", "Stalled")):  # fmt: skip
        fast, ref = _stages.frozen_text(values), np.array(values, dtype=str)
        assert fast.dtype == ref.dtype and fast.shape == ref.shape
        np.testing.assert_array_equal(fast, ref)
        assert not fast.flags.writeable
    typed = np.array(["a", "bcd"])
    np.testing.assert_array_equal(_stages.frozen_text(typed), typed)
