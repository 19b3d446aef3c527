"""Tests of codesign.app.compose: every shipped study becomes the library's specs one way."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from codesign import study
from codesign.app.compose import gain_bounds, nlp_options, synthesis_spec
from codesign.model import ContactGeometry
from codesign.nlp import DEFAULT_OMEGA0, MARGIN_FLOOR, Combination, build_nlp
from codesign.synthesis import prepare, solvers_for

STUDIES = sorted((Path(__file__).resolve().parents[1] / "studies").glob("*.toml"))


@pytest.fixture(  # the three-finger study builds a model of seconds: slow
    scope="module", ids=lambda p: p.stem,
    params=[pytest.param(p, marks=pytest.mark.slow) if p.stem == "table1_three_finger" else p
            for p in STUDIES],
)  # fmt: skip
def shipped(request):
    return study.load(request.param)


def test_every_study_is_tested():
    assert len(STUDIES) >= 5


def test_gain_bounds_follow_the_control_table_by_kind_of_gain(shipped):
    c = shipped.control
    lower, upper = gain_bounds(shipped)
    names = solvers_for(synthesis_spec(shipped)).model.controller.gain_names
    assert len(lower) == len(upper) == len(names)
    for name, lo, hi in zip(names, lower, upper, strict=True):
        stiffness = name.startswith("kp")
        if "as" in name:  # written out here on purpose: the test spells the grammar itself
            bound = c.kpas_max if stiffness else c.kdas_max
            assert (lo, hi) == (-bound, bound), name
        else:
            assert hi == (c.kp_max if stiffness else c.kd_max), name


def test_omega0_left_out_of_a_study_is_the_nlp_default_and_a_given_one_is_kept(shipped):
    assert shipped.control.omega0 is None
    assert nlp_options(shipped).omega0 == DEFAULT_OMEGA0 == 900.0
    given = replace(shipped, control=replace(shipped.control, omega0=123.0))
    assert nlp_options(given).omega0 == 123.0


def test_a_zero_margin_is_raised_to_the_floor_by_the_nlp_options(shipped):
    zero = replace(shipped, control=replace(shipped.control, margin_min=0.0))
    assert nlp_options(zero).margin_min == MARGIN_FLOOR
    assert nlp_options(shipped).margin_min == max(shipped.control.margin_min, MARGIN_FLOOR)


def test_force_stage_cone_is_the_nlps_slope_bound_as_a_force_ratio(shipped):
    """The force stage uses exactly the cone the NLP imposes through its slope bounds."""
    # 12 boundary samples at most: the cone does not depend on them, and the table-1
    # study's 54 would send 148,824 triples through the force stage
    few = replace(shipped, search=replace(shipped.search, samples=min(shipped.search.samples, 12)))
    spec = synthesis_spec(few)
    solvers = solvers_for(spec)
    law, problem = solvers.model.contact_law, solvers.problem
    mu, margin = law.mu, shipped.contact.friction_margin
    if hasattr(law, "nu"):  # Hertz–Walton: bound μ(2−ν)/(2(1−ν)), force ratio 2c(1−ν)/(2−ν)
        slope_max = margin * mu * (2 - law.nu) / (2 * (1 - law.nu))
        cone = 2 * slope_max * (1 - law.nu) / (2 - law.nu)
    else:  # linear springs: bound μ k_n / k_t, force ratio c k_t / k_n
        slope_max = margin * mu * law.k_n / law.k_t
        cone = slope_max * law.k_t / law.k_n
    np.testing.assert_allclose(cone, margin * mu, rtol=1e-14)
    # the NLP's own bounds on the loading slopes
    nlp = build_nlp(problem, spec.options)
    _name, boundary, outline, combos, stage = prepare(spec)[0]
    j = int(np.flatnonzero(stage.feasible)[0])
    idx, sc = combos.indices[j], spec.scenarios[0]
    geometry = ContactGeometry(points=boundary.points[idx], normals=boundary.normals[idx],
                               curvature=boundary.curvature[idx])  # fmt: skip
    comb = Combination(geometry=geometry, pose=sc.pose, mass=sc.mass, inertia=sc.inertia,
                       outline_points=outline[0], outline_normals=outline[1], dn=stage.dn[j],
                       slopes=stage.slopes[j])  # fmt: skip
    inputs = nlp.solver_inputs(comb, spec.cell_bounds()[0][0], spec.cell_bounds()[1][0])
    sl = nlp.layout.slopes
    np.testing.assert_allclose(inputs.ubx[sl], slope_max, rtol=1e-12)
    np.testing.assert_allclose(inputs.lbx[sl], -slope_max, rtol=1e-12)
    # ... and the force stage and the verification use the same ratio
    np.testing.assert_allclose(stage.mu_eff, cone, rtol=1e-12)
    np.testing.assert_allclose(problem.friction_cone(), cone, rtol=1e-12)
    ok = stage.feasible
    assert np.all(np.abs(stage.f_t[ok]) <= cone * stage.f_n[ok] * (1 + 1e-9))
