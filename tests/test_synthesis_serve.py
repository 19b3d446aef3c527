"""One gripper for a product family: every object's verdict, and the largest subset.

A reduced copy of ``studies/family_parallel_jaw.toml`` (the first 2 ovals and 2
rounded boxes, 8 boundary samples) runs end to end in this process. The claims
are checked against what the code does not compute the same way: the stored
linearisation's eigenvalues (numpy) for the decay rate, the criterion margin
recomputed from ``D``, ``Kp``, ``Kd`` with numpy's eigenvalues, and the shared
dimensions and gains compared across the objects' grasps.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from codesign import study
from codesign.app.compose import synthesis_spec
from codesign.synthesis import _serve as serve
from codesign.synthesis import refine, run_synthesis

FAMILY = Path(__file__).resolve().parents[1] / "studies" / "family_parallel_jaw.toml"
REDUCED = {"family.ell.count": 2, "family.box.count": 2, "search.samples": 8}


@pytest.fixture(scope="module")
def family():
    # the nonlinear simulation in the refinement (the CLI runs it as a stage of its own)
    spec = replace(synthesis_spec(study.load(FAMILY, REDUCED)), simulate=True)
    return spec, run_synthesis(spec, on_log=lambda _text: None)


def _margin(D, Kp, Kd) -> float:
    """The criterion margin from its definition, with numpy's eigenvalues."""
    w, V = np.linalg.eigh(D)
    n = V @ np.diag(w**-0.5) @ V.T
    sym = lambda K: 0.5 * (K + K.T)  # noqa: E731
    asym = lambda K: 0.5 * (K - K.T)  # noqa: E731
    alpha = np.linalg.eigvalsh(n @ sym(Kp) @ n)[0]
    beta = np.linalg.eigvalsh(n @ sym(Kd) @ n)[0]
    gamma = np.linalg.norm(n @ asym(Kp) @ n, 2)
    delta = np.linalg.norm(n @ asym(Kd) @ n, 2)
    return 1 - (gamma**2 + beta * gamma * delta) / (alpha * beta**2)


def test_the_family_expands_to_both_kinds_and_the_study_has_twenty_items():
    full = study.load(FAMILY)
    assert len(full.objects) == 20
    assert {o.shape for o in full.objects} == {"ellipse", "polygon"}
    scales = [o.a / 0.040 for o in full.objects if o.shape == "ellipse"]
    assert min(scales) < 0.85 and max(scales) > 1.15  # the family spans its ±30 % range
    spec = synthesis_spec(study.load(FAMILY, REDUCED))
    assert [s.name for s in spec.scenarios] == ["ell01", "ell02", "box01", "box02"]


@pytest.mark.slow
def test_every_item_is_served_by_one_certified_gripper_that_the_simulation_confirms(family):
    spec, result = family
    ref = result.refined
    assert result.success and ref.success, ref.message
    assert [c.object_name for c in ref.scenarios] == ["ell01", "ell02", "box01", "box02"]
    shared = np.asarray(spec.shared_dims)
    first = ref.scenarios[0]
    for case in ref.scenarios:
        assert case.success and case.certified, (case.object_name, case.message)
        assert case.simulation == "decays", case.object_name
        # one gripper: the shared dimensions and (shared gains) the one controller
        np.testing.assert_array_equal(case.point.dims[shared], first.point.dims[shared])
        if ref.method.endswith("shared gains"):
            np.testing.assert_array_equal(case.gains, first.gains)
        lin = case.verification.linearization
        rate = -np.max(np.linalg.eigvals(np.asarray(lin.A)).real)
        assert rate > 0
        np.testing.assert_allclose(case.decay_rate, rate, rtol=1e-8)
        m = _margin(np.asarray(lin.D), np.asarray(lin.Kp), np.asarray(lin.Kd))
        np.testing.assert_allclose(case.margin, m, rtol=1e-7, atol=1e-9)
        assert m > 0
    assert ref.worst_margin == min(c.margin for c in ref.scenarios)


@pytest.mark.slow
def test_an_object_with_no_feasible_grasp_in_the_cell_is_named_and_the_rest_served(family):
    spec, result = family
    cell = result.best_cell
    # a fifth item that no combination of this cell holds (its table emptied here)
    st = result.studies[1]
    none = replace(st, name="ell02_heavy", feasible=np.zeros_like(st.feasible))
    extra = replace(spec.scenarios[1], name="ell02_heavy")
    spec5 = replace(spec, scenarios=(*spec.scenarios, extra))
    ref = refine(spec5, (*result.studies, none), cell, simulate=False, on_log=lambda _t: None)
    assert not ref.success
    by = {c.object_name: c for c in ref.scenarios}
    assert list(by) == ["ell01", "ell02", "box01", "box02", "ell02_heavy"]
    assert all(by[n].success and by[n].certified for n in ["ell01", "ell02", "box01", "box02"])
    assert not by["ell02_heavy"].success
    assert by["ell02_heavy"].message == f"no feasible combination in cell {cell}"
    assert "ell02_heavy: no feasible combination" in ref.message
    np.testing.assert_allclose(ref.dims, result.refined.dims, rtol=1e-6, atol=1e-9)


@pytest.mark.slow
def test_when_the_nlp_over_all_fails_the_largest_subset_is_refined_and_all_get_verdicts(
    family, monkeypatch
):
    spec, result = family
    real, calls = serve._attempt, []

    def first_fails(*args, **kwargs):  # the NLP over every object's best grasp fails
        calls.append(len(args[2]))
        if len(calls) == 1:
            return None, "Restoration_Failed", 0, 0.0, None, None
        return real(*args, **kwargs)

    monkeypatch.setattr(serve, "_attempt", first_fails)
    ref = refine(spec, result.studies, result.best_cell, simulate=False,
                 on_log=lambda _t: None)  # fmt: skip
    assert calls[0] == 4 and len(calls) >= 2, calls  # then the subset's own NLP
    assert [c.object_name for c in ref.scenarios] == ["ell01", "ell02", "box01", "box02"]
    served = [c for c in ref.scenarios if c.success]
    assert served, ref.message
    assert "the multi-scenario NLP from the cell's solutions failed (Restoration_Failed)" in (
        ref.message
    )
    for c in ref.scenarios:
        assert c.success or c.message, c.object_name  # every object: served, or why not
    if ref.success:  # every object served: by the subset's NLP, one gripper
        assert ref.method.startswith("multi-scenario NLP")
        shared = np.asarray(spec.shared_dims)
        for c in served:
            np.testing.assert_array_equal(c.point.dims[shared], served[0].point.dims[shared])


@pytest.mark.slow  # its module fixture runs the reduced family
def test_the_largest_cell_is_the_one_most_objects_reach(family):
    from codesign.synthesis._cells import intersect
    from codesign.synthesis._driver import _largest_cell

    _, result = family
    sts = result.studies
    feas = [st.feasible.copy() for st in sts]
    feas[0][:, :] = False
    feas[0][:, 2] = True  # object 0 reaches cell 2 only
    inter = intersect(feas, [st.combinations.indices for st in sts],
                      [st.boundary.n for st in sts], [st.margin for st in sts])  # fmt: skip
    reached = np.sum(np.asarray(inter.count) > 0, axis=0)
    cell = _largest_cell(inter, len(sts))
    assert reached[cell] == reached.max()
    nobody = [np.zeros_like(f) for f in feas]
    none = intersect(nobody, [st.combinations.indices for st in sts],
                     [st.boundary.n for st in sts], [st.margin for st in sts])  # fmt: skip
    assert _largest_cell(none, len(sts)) == -1
