"""Algorithm 6.1's attempt policy loses nothing: the default policy against a long reference.

The demo study (``studies/whole_arm_ellipse.toml``) at reduced samples is run twice
with the same NLP: once with the default :class:`codesign.nlp.SolvePolicy` (geometry
screen, attempts of 200 and 100 iterations, retries only after running out of
iterations or stalling, the stall rule) and once with the reference — one attempt of
3000 IPOPT iterations, no screen, no stall rule. The reference is the independent
check: every pair it finds feasible the default must find, and the design must be
the same.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from codesign import study
from codesign.app.compose import synthesis_spec
from codesign.nlp import SolvePolicy
from codesign.synthesis import run_synthesis

DEMO = Path(__file__).resolve().parents[1] / "studies" / "whole_arm_ellipse.toml"
SAMPLES = 5  # boundary samples: the reference's 3000-iteration failures stay affordable


@pytest.fixture(scope="module")
def runs():
    spec = synthesis_spec(study.load(DEMO, {"search.samples": SAMPLES}))
    ipopt = {**dict(spec.options.ipopt), "max_iter": 3000}
    reference = replace(spec, policy=SolvePolicy.single(3000),
                        options=replace(spec.options, ipopt=tuple(ipopt.items())))  # fmt: skip
    union = replace(spec, policy=replace(spec.policy, screen_union=True))
    return run_synthesis(spec), run_synthesis(reference), run_synthesis(union)


@pytest.mark.slow
def test_default_policy_finds_the_feasible_pairs_and_design_of_one_attempt_of_3000(runs):
    default, reference, _ = runs
    got, want = default.studies[0], reference.studies[0]
    assert want.feasible.any()  # the comparison has something to lose
    lost = np.argwhere(want.feasible & ~got.feasible)
    assert lost.size == 0, f"pairs (combination, cell) the reference finds, the default not: {lost}"
    np.testing.assert_array_equal(got.feasible, want.feasible)
    assert default.best_cell == reference.best_cell >= 0
    np.testing.assert_allclose(default.refined.dims, reference.refined.dims, rtol=1e-6,
                               atol=1e-9)  # fmt: skip
    # and it spends far fewer iterations doing so
    reached = want.iterations > 0
    assert got.iterations[reached].sum() < 0.5 * want.iterations[reached].sum()


@pytest.mark.slow  # its module fixture runs three syntheses
def test_default_policy_records_why_a_pair_failed(runs):
    default, _, _ = runs
    st = default.studies[0]
    failed = (st.iterations > 0) & ~st.feasible
    statuses = set(np.asarray(st.status)[failed].tolist())
    assert statuses <= {"Screen_Infeasible", "Stalled", "Maximum_Iterations_Exceeded",
                        "Infeasible_Problem_Detected", "Verification_Failed",
                        "Restoration_Failed"}  # fmt: skip
    for j, c in zip(*np.nonzero(failed), strict=True):
        assert st.message[j, c]  # every failure says why


@pytest.mark.slow  # its module fixture runs three syntheses
def test_union_screen_rejects_only_pairs_no_cell_of_the_reference_solves(runs):
    per_cell, reference, union_run = runs
    st = union_run.studies[0]
    union = np.char.find(np.asarray(st.message, dtype=str), "union of the reached cells") >= 0
    assert union.any()  # the union screen rejected combinations here
    assert np.all(np.asarray(st.status)[union] == "Screen_Infeasible")
    assert not reference.studies[0].feasible[union].any()
    # the same feasible pairs and design as screening cell by cell, for fewer iterations
    np.testing.assert_array_equal(st.feasible, per_cell.studies[0].feasible)
    np.testing.assert_array_equal(union_run.refined.dims, per_cell.refined.dims)
    assert st.iterations.sum() < per_cell.studies[0].iterations.sum()


def _unit_of(spec, combination: int):
    """The work unit of one combination of ``spec``'s first object (its force stage's start)."""
    from codesign.scenario import pad_radii
    from codesign.synthesis import prepare, solvers_for
    from codesign.synthesis._driver import _units

    solvers = solvers_for(spec)
    _, boundary, outline, combos, fs = prepare(spec)[0]
    lower, upper = spec.cell_bounds()
    units = _units(replace(spec, chunk_size=1), 0, boundary, combos, fs, outline, solvers.problem,
                   pad_radii(solvers.model), lower, upper)  # fmt: skip
    (unit,) = [u for u in units if list(u.combination_ids) == [combination]]
    return solvers.nlp, unit


@pytest.mark.slow
def test_an_attempt_still_converging_at_its_limit_goes_on_and_finds_its_pair():
    # demo study, 16 samples: pair (combination 197, cell 1) converges in 65 IPOPT
    # iterations. With attempts of 50 iterations it is lost unless an attempt still
    # promising at its limit goes on (as one that old default attempts of 200 cut did)
    from codesign.synthesis import solve_unit

    spec = synthesis_spec(study.load(DEMO, {"search.samples": 16}))
    nlp, unit = _unit_of(spec, 197)
    reference = solve_unit(nlp, replace(unit, policy=SolvePolicy.single(3000)))[1]
    assert reference.success and reference.iterations > 50  # the independent check finds it
    short = replace(unit.policy, max_iter=(50,), stall_window=40)
    cut = solve_unit(nlp, replace(unit, policy=replace(short, extend_to=0)))[1]
    assert not cut.success and cut.status == "Maximum_Iterations_Exceeded"
    extended = solve_unit(nlp, replace(unit, policy=short))[1]
    assert extended.success and extended.cell == 1
    # the same iterates as the reference's: going on changes nothing but when it stops
    np.testing.assert_allclose(extended.dims, reference.dims, rtol=1e-9, atol=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize("combination", [1601, 1645])
def test_a_near_feasible_screen_rejection_is_decided_by_the_full_solve(combination):
    # demo study, 48 samples: the geometry screen (a relaxation) finds pair
    # (combination, cell 0) locally infeasible although the reference solve from the
    # same start converges; the screen stopped within confirm_below of feasible, so a
    # short full solve decides, and finds the pair
    from codesign.synthesis import solve_unit

    spec = synthesis_spec(study.load(DEMO, {"search.samples": 48}))
    nlp, unit = _unit_of(spec, combination)
    reference = solve_unit(nlp, replace(unit, policy=SolvePolicy.single(3000)))[0]
    assert reference.success and reference.cell == 0  # the independent check finds it
    eager = solve_unit(nlp, replace(unit, policy=replace(unit.policy, confirm_below=0.0)))[0]
    assert eager.status == "Screen_Infeasible"  # the screen's local verdict alone loses it
    assert "least violation" in eager.message
    found = solve_unit(nlp, unit)[0]
    assert found.success and found.cell == 0
