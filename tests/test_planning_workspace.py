"""Tests of the planner's per-pad workspace pre-selection against closed-form reach.

The parallel-jaw gripper's pad centres move on two horizontal segments (finger
tips at ``palm_y + finger_length``, left ``x ∈ [palm_x − travel, palm_x]``, right
``x ∈ [palm_x, palm_x + travel]``): the test may only reject what no finger
position reaches, and must reject what is farther than its stated error.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import casadi as ca
import numpy as np

import codesign as cds
import gripper_topologies
from codesign.app.compose import plan_options, synthesis_spec
from codesign.contact import rubber_like
from codesign.model import GraspModel
from codesign.planning import Planner
from codesign.planning._workspace import pad_workspaces
from codesign.scenario import reach_solver
from codesign.synthesis import solvers_for

STUDY = Path(__file__).resolve().parents[1] / "studies" / "plan_parallel_jaw.toml"
TRAVEL = 0.1  # [m] the topology's default finger travel


def _segment_distance(points, x0, x1, y):
    """Distance [m] of points (m, 2) from the horizontal segment [x0, x1] × {y}."""
    dx = np.maximum(0.0, np.maximum(x0 - points[:, 0], points[:, 0] - x1))
    return np.hypot(dx, points[:, 1] - y)


def test_the_pad_workspace_rejects_exactly_the_unreachable_centres_up_to_its_error():
    topo = gripper_topologies.load("parallel_jaw")
    model = GraspModel(topo, rubber_like(), "scalar")
    dims = topo.dimension_vector(palm_x=0.01, palm_y=0.02, finger_length=0.1, tip_radius=0.012)
    q, d = ca.SX.sym("q_g", model.n_g), ca.SX.sym("dims", topo.n_dims)
    fk = model.kinematics.forward(q_g=q, dims=d)
    centres = ca.Function("pad_centres", [q, d], [ca.vec(fk["pad_centres"])])
    work = pad_workspaces(model, centres, dims, dims)
    rng = np.random.default_rng(3)
    points = np.column_stack([rng.uniform(-0.15, 0.15, 4000), rng.uniform(0.11, 0.13, 4000)])
    miss = work.unreachable(np.stack([points, points], axis=1), np.zeros((4000, 2)))
    y = 0.02 + 0.1
    for pad, (x0, x1) in enumerate(((0.01 - TRAVEL, 0.01), (0.01, 0.01 + TRAVEL))):
        dist = _segment_distance(points, x0, x1, y)
        assert np.all(dist[miss[:, pad]] > 0)  # never rejects a reachable centre
        assert np.all(miss[dist > work.error[pad] + 1e-6, pad])  # rejects beyond the error
        assert np.any(miss[:, pad]) and not np.all(miss[:, pad])
    assert np.all(work.error < 2e-3)  # 41 levels over 0.1 m: 1.25 mm
    # a free tip radius moves the centre a contact needs: no test then
    lo, hi = dims.copy(), dims.copy()
    i = topo.dimension_index("tip_radius")
    lo[i], hi[i] = 0.008, 0.016
    assert pad_workspaces(model, centres, lo, hi) is None


def test_the_workspace_preselection_does_not_change_the_parallel_jaw_plan():
    study = cds.study.load(STUDY)
    spec = synthesis_spec(study)
    nlp = solvers_for(spec).nlp
    dims = np.array([d.nominal for d in study.gripper.dimensions])
    scenario = spec.scenarios[0]
    options = replace(plan_options(study), samples=8)
    # the generic reach search, not the chain-by-chain screen (which would reject the
    # same rows first): the workspace test alone, checked by the batched reach search
    with_planner, plain = Planner(nlp, options), Planner(nlp, replace(options, preselect=False))
    for planner in (with_planner, plain):
        planner.chains, planner.reach = None, reach_solver(nlp)
    with_pre = with_planner.plan(scenario, dims)
    without = plain.plan(scenario, dims)
    assert with_pre.success and without.success
    assert with_pre.best.combination == without.best.combination
    np.testing.assert_allclose(with_pre.best.total_force, without.best.total_force, rtol=1e-9)
    rejected = np.char.startswith(with_pre.message.astype(str), "a pad cannot reach")
    # the reach search itself, on every rejected combination the force stage keeps
    cands = plain.candidates(scenario, dims)
    rows = [j for j in cands.order if rejected[j]][:16]
    assert rows
    assert all(step.status == "Unreachable" for step in plain.evaluate(scenario, cands, rows))
