"""Tests of seed 003's discrete cases on the three-finger study (Table 1 in the plane).

The reference is case E, :func:`codesign.planning.exhaustive_plan`: every ordered
triple through the force stage, the reach search and the NLP, none pruned. The
pruned searches of :class:`~codesign.planning.Planner` (case F: pre-selection and
the force bound; case G: first feasible) must agree with it, at a reduced number
of boundary samples so that E stays cheap.
"""

from __future__ import annotations

import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from codesign import study as study_io
from codesign.app.compose import plan_options, synthesis_spec
from codesign.objects import ExcludedSamplesWarning
from codesign.planning import Planner, exhaustive_plan
from codesign.synthesis import solvers_for

STUDY = Path(__file__).resolve().parents[1] / "studies" / "table1_three_finger.toml"
SAMPLES = 6  # 120 ordered triples; none on a corner of the square (corners: 2·4 | N)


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
    return solvers.nlp, spec.scenarios[0], dims, options, exhaustive


def test_case_e_solves_every_force_feasible_reachable_triple_and_prunes_none(table1):
    _, _, _, _, e = table1
    assert len(e.combinations) == SAMPLES * (SAMPLES - 1) * (SAMPLES - 2)
    assert e.success
    assert not np.any(np.isin(e.status, ["Pruned_By_Bound", "Not_Evaluated"]))
    solved = ~np.isin(e.status, ["Force_Infeasible", "Unreachable", "Collision"])
    assert e.n_solves >= solved.sum() > 1  # more than one grasp competes
    np.testing.assert_allclose(e.best.total_force, np.nanmin(e.total_force), rtol=0)
    assert len(e.ranking) == np.sum(np.isfinite(e.total_force))


def test_case_f_preselected_and_pruned_finds_the_exhaustive_best_grasp(table1):
    nlp, scenario, dims, options, e = table1
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExcludedSamplesWarning)
        f = Planner(nlp, replace(options, preselect=True)).plan(scenario, dims)
    assert f.success
    np.testing.assert_array_equal(f.combinations[f.best.combination],
                                  e.combinations[e.best.combination])  # fmt: skip
    np.testing.assert_allclose(f.best.total_force, e.best.total_force, rtol=1e-6)
    assert f.n_solves < e.n_solves
    # whatever pre-selection rejected, the exhaustive search found no grasp there
    rejected = np.isin(f.status, ["Preselect_Rejected", "Unreachable", "Collision"])
    assert not np.any(np.isfinite(e.total_force[rejected]))


def test_case_g_first_feasible_grasp_is_one_the_exhaustive_search_verified(table1):
    nlp, scenario, dims, options, e = table1
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExcludedSamplesWarning)
        g = Planner(nlp, replace(options, first_feasible=True)).plan(scenario, dims)
    assert g.success and g.n_solves < e.n_solves
    row = g.best.combination
    assert np.isfinite(e.total_force[row])
    assert g.best.total_force >= e.best.total_force * (1 - 1e-6)
