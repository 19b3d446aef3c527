"""Tests of the records declared once: the stability record and the work unit's row.

The stability record (:class:`codesign.stability.StabilityRecord`) is composed by
the solution record, a stored design and the gain maps; the work unit's row
(:class:`codesign.synthesis.CellRecord`, also ``codesign.results.FeasibilityRow``)
gives the ``/feasibility`` tables their columns.
"""

from __future__ import annotations

import ast
import dataclasses
import math
from dataclasses import replace
from pathlib import Path

import h5py
import numpy as np
import pytest
import test_results as T

import codesign
from codesign import results
from codesign.maps import GainMap, GainSweep, gain_section, sweep
from codesign.nlp import Verification
from codesign.results import DesignView, FeasibilityRow, FeasibilityTable, MapView
from codesign.results._units import SCALARS, VECTORS, read_units
from codesign.stability import StabilityRecord, criterion, decay_rate
from codesign.synthesis import CellRecord, ScenarioStudy

PACKAGE = Path(codesign.__file__).resolve().parent
STABILITY = {"margin": "1", "certified": "1", "decay_rate": "1/s", "alpha": "1/s^2",
             "beta": "1/s", "gamma": "1/s^2", "delta": "1/s"}  # fmt: skip
"""The stability record's fields and their units in the file (results/README.md): the one
list of them in the tests, in the order of a stored map's arrays."""
ROW = (
    ("scenario", None, "key", None), ("combination", None, "key", None),
    ("cell", None, "key", None), ("success", "feasible", "bool", "1"),
    ("status", "status", "str", ""), ("message", "message", "str", ""),
    ("iterations", "iterations", "int", "1"), ("attempts", "attempts", "int", "1"),
    ("solve_time", "solve_time", "float", "s"), ("objective", "objective", "float", None),
    ("margin", "margin", "float", "1"), ("decay_rate", "decay_rate", "float", "1/s"),
    ("certified", "certified", "bool", "1"), ("reach_residual", "reach_residual", "float", "m"),
    *((v, v, "vector", None) for v in ("dims", "q_g", "gains", "dn", "slopes", "f_n", "f_t",
                                       "tau_star")),
)  # fmt: skip
"""The work unit's row: (field, ``/feasibility`` dataset, kind, units; None: set by the study),
as results/README.md documents the tables: the one list of them in the tests."""
ROW_KIND = {ds or name: kind for name, ds, kind, _ in ROW}
"""The row's ``/feasibility`` datasets and their kinds."""
QUANTITIES = {"alpha", "beta", "gamma", "delta"}
COMPOSERS = (Verification, DesignView, MapView, GainMap, GainSweep)
"""The records that hold a StabilityRecord as their ``stability`` field."""


def _class_fields() -> dict[str, set[str]]:
    """``module:Class`` → the names the class declares as annotated fields, over the package."""
    out = {}
    for path in PACKAGE.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ClassDef):
                annotated = [s for s in node.body if isinstance(s, ast.AnnAssign)]
                names = {s.target.id for s in annotated if isinstance(s.target, ast.Name)}
                out[f"{path.relative_to(PACKAGE).as_posix()}:{node.name}"] = names
    return out


def test_the_stability_record_declares_exactly_the_listed_fields_with_units():
    assert tuple(f.name for f in StabilityRecord.fields()) == tuple(STABILITY)
    assert StabilityRecord.units() == STABILITY


def test_no_class_but_the_stability_record_and_the_criterion_declares_the_criterion_quantities():
    found = _class_fields()
    owners = sorted(k for k, names in found.items() if names & QUANTITIES)
    # Criterion is the criterion's own output (with its rounding bounds, no decay rate)
    assert owners == ["stability/_criterion.py:Criterion", "stability/_record.py:StabilityRecord"]
    assert found["stability/_record.py:StabilityRecord"] == set(STABILITY)


def test_the_walk_sees_a_class_that_redeclares_the_quantities(tmp_path, monkeypatch):
    probe = tmp_path / "pkg"
    probe.mkdir()
    (probe / "m.py").write_text("class Copy:\n    alpha: float\n    margin: float\n")
    monkeypatch.setattr(f"{__name__}.PACKAGE", probe)
    assert _class_fields() == {"m.py:Copy": {"alpha", "margin"}}


@pytest.mark.parametrize("cls", COMPOSERS, ids=lambda c: c.__name__)
def test_each_composer_holds_the_record_and_reads_its_fields_through(cls):
    names = {f.name for f in dataclasses.fields(cls)}
    assert "stability" in names and not names & set(STABILITY)
    for name in STABILITY:
        assert isinstance(getattr(cls, name), property), name


def test_a_refined_scenario_reads_the_record_through_and_certifies_only_a_verified_grasp():
    from codesign.synthesis import RefinedScenario

    _, result, _ = T._designs()["arm"]
    v = result.verification  # a verified grasp, its record said certified
    v = replace(v, stability=replace(v.stability, certified=True))
    for ok in (True, False):
        case = RefinedScenario(0, "ellipse", 0, np.zeros(2, dtype=int), replace(v, ok=ok))
        assert case.certified is ok  # an unverified grasp is never certified
        assert case.stability.certified is ok and v.stability.certified is True
        for name in STABILITY:
            if name != "certified":
                assert getattr(case, name) == getattr(v.stability, name), name
    assert {f.name for f in dataclasses.fields(RefinedScenario)}.isdisjoint(STABILITY)


def test_the_csv_exports_have_a_column_for_every_field_of_their_records():
    from codesign.results import _export as E
    from codesign.synthesis import CellRecord

    scalars = [c for c, _, _, _ in CellRecord.columns(("bool", "int", "float", "str"))]
    vectors = [c for c, _, _, _ in CellRecord.columns(("vector",))]
    assert sorted(ds for ds, _, _ in E._TABLE_SCALARS) == sorted(["done", *scalars])
    assert [ds for ds, _ in E._TABLE_VECTORS] == vectors
    assert [ds for ds, _, unit in E._TABLE_SCALARS if unit] == [
        ds for ds, _, _ in E._TABLE_SCALARS if ROW_KIND.get(ds) in ("int", "float")]  # fmt: skip
    quantities = [n for n in STABILITY if n != "certified"]  # certified: a leading column
    assert list(E._DESIGN_QUANTITIES[: len(quantities)]) == quantities
    assert "certified" in E._DESIGN_LABELS


def test_the_result_reads_the_record_through_its_verification():
    _, result, _ = T._designs()["arm"]
    v = result.verification
    assert isinstance(v.stability, StabilityRecord)
    for name in STABILITY:
        assert getattr(result, name) == getattr(v, name) == getattr(v.stability, name), name


def _section(a, b, g, d):
    """``D = I``, ``Kp = aI + gĴ``, ``Kd = bI + dĴ`` (mass-normalised already)."""
    J = np.array([[0.0, -1.0], [1.0, 0.0]])
    return np.eye(2), a * np.eye(2) + g * J, b * np.eye(2) + d * J


@pytest.mark.parametrize(
    "a, b, g, d", [(4.0, 1.0, 0.5, 0.3), (4.0, 0.5, 1.5, 0.2), (2.0, 3.0, 0.0, 0.0)]
)
def test_of_a_criterion_gives_the_closed_form_quantities_and_the_exact_rate(a, b, g, d):
    D, Kp, Kd = _section(a, b, g, d)
    rec = StabilityRecord.of(criterion(D, Kp, Kd), decay_rate(D, Kp, Kd))
    assert (rec.alpha, rec.beta, rec.gamma, rec.delta) == pytest.approx((a, b, abs(g), abs(d)))
    margin = 1.0 - (g**2 + b * abs(g) * abs(d)) / (a * b**2)
    assert rec.margin == pytest.approx(margin)
    assert rec.certified is bool(margin > 0)
    # with z = x1 + i x2, the system is z'' + (b + i d) z' + (a + i g) z = 0 (Ĵ is i):
    # its rate is the least −Re of the two roots of the complex quadratic
    roots = np.roots([1.0, b + 1j * d, a + 1j * g])
    assert rec.decay_rate == pytest.approx(-max(roots.real), rel=1e-9)
    assert all(type(getattr(rec, n)) is (bool if n == "certified" else float) for n in STABILITY)


def test_a_batch_gives_arrays_and_nan_gives_an_uncertified_record():
    D, Kp, Kd = _section(4.0, 1.0, 0.5, 0.3)
    Kp = np.stack([Kp, -Kp, Kp])
    rec = StabilityRecord.of(criterion(D, Kp, Kd), decay_rate(D, Kp, Kd))
    assert rec.margin.shape == (3,) and rec.certified.dtype == bool
    np.testing.assert_array_equal(rec.certified, [True, False, True])
    assert rec.margin[1] == -math.inf and rec.decay_rate[1] < 0  # Kp = −(4I + 0.5Ĵ): unstable
    nan = StabilityRecord.nan()
    assert nan.certified is False
    assert all(math.isnan(getattr(nan, n)) for n in STABILITY if n != "certified")


def test_a_failed_verification_reads_through_nan_quantities():
    model, _, _ = T._designs()["arm"]
    v = Verification.failed(model, None, "no grasp")
    assert v.stability.certified is False and v.certified is False
    assert math.isnan(v.margin) and math.isnan(v.alpha) and math.isnan(v.decay_rate)


def test_read_through_refuses_a_class_that_defines_a_field_itself():
    from codesign._util import reads_through

    class Own:
        margin = 1.0

    with pytest.raises(TypeError, match="margin"):
        reads_through("stability", StabilityRecord)(Own)


def test_a_gain_map_and_its_sweep_hold_one_record_of_grid_arrays():
    model, result, _ = T._designs()["arm"]
    gmap = gain_section(model, result.point, ("kpas", "kdas"), resolution=(4, 3),
                        robust_resolution=21)  # fmt: skip
    for name in STABILITY:
        assert getattr(gmap, name).shape == (4, 3) and not getattr(gmap, name).flags.writeable
    # the design point of a section lies on no grid node in general; the sweep through the
    # design's own gains reproduces the solution record's values at the design point
    j = list(gmap.gain_names).index("kpas")
    line = sweep(model, result.point, "kpas", [float(result.point.gains[j])])
    for name in ("alpha", "beta", "gamma", "delta", "margin", "decay_rate"):
        assert getattr(line, name)[0] == pytest.approx(getattr(result, name), rel=1e-9), name


# ---------------------------------------------------------------------------
# the work unit's row and the /feasibility columns
# ---------------------------------------------------------------------------


def test_the_results_row_is_the_synthesis_cell_record():
    assert FeasibilityRow is CellRecord


def test_the_row_declares_the_listed_fields_and_the_columns_follow_from_them():
    fields = dataclasses.fields(CellRecord)
    assert [(f.name, f.metadata["kind"], f.metadata["units"]) for f in fields] == [
        (name, kind, units) for name, _, kind, units in ROW
    ]
    scalars = [r for r in ROW if r[2] in ("bool", "int", "float", "str")]
    assert list(SCALARS) == [(ds, name, kind, units) for name, ds, kind, units in scalars]
    assert VECTORS == tuple(ds for _, ds, kind, _ in ROW if kind == "vector")
    listed = tuple((ds, name, kind, units) for name, ds, kind, units in ROW if kind != "key")
    assert CellRecord.columns() == listed
    columns = [ds for _, ds, kind, _ in ROW if kind != "key"]
    assert [f.name for f in dataclasses.fields(FeasibilityTable)] == ["scenario", "done", *columns]
    study = [f.name for f in dataclasses.fields(ScenarioStudy)]
    assert study == ["name", "boundary", "outline_points", "outline_normals", "combinations",
                     "forces", *columns]  # fmt: skip


def test_a_written_feasibility_table_has_one_dataset_per_row_field_with_its_units(tmp_path):
    path = T._uninterrupted(tmp_path / "run.h5")
    scales = {"combination", "cell", "dimension", "joint", "gain", "contact"}
    with h5py.File(path, "r") as f:
        g = f["feasibility"]["ellipse"]
        assert set(g) - scales == {"done", *(ds for _, ds, kind, _ in ROW if kind != "key")}
        for _, ds, kind, units in ROW:
            if kind in ("key", "vector"):
                continue
            if units is not None:
                assert g[ds].attrs["units"] == units, ds
            stored = "str" if h5py.check_string_dtype(g[ds].dtype) else g[ds].dtype.kind
            assert stored == {"bool": "b", "int": "i", "float": "f", "str": "str"}[kind], ds
        design, gmap = f["designs"]["arm"], f["maps"]["arm_kpas_kdas"]
        for name, units in STABILITY.items():
            assert design[name].attrs["units"] == units == gmap[name].attrs["units"], name
        assert list(gmap.attrs["auxiliary_signals"]) == [n for n in STABILITY if n not in
                                                         ("margin", "certified")]  # fmt: skip
    with results.open(path) as res:
        written = T._designs()["arm"][1]
        stored = res.designs["arm"].stability
        for name in STABILITY:
            assert getattr(stored, name) == getattr(written, name), name
        table = res.feasibility["ellipse"]
        row = T._rows("ellipse", 0)[0]
        assert table.feasible[0, row.cell] == row.success
        assert table.margin[0, row.cell] == row.margin
        stored_map = res.maps["arm_kpas_kdas"].stability
        np.testing.assert_array_equal(stored_map.margin, T._gain_map().margin)


def test_a_stored_row_reads_back_as_the_same_cell_record(tmp_path):
    path = T._uninterrupted(tmp_path / "run.h5")
    with h5py.File(path, "r") as f:
        rows = read_units(f["feasibility"]["ellipse"], 0, np.array([1]))
    back = [CellRecord(**r) for r in rows]
    for orig in T._rows("ellipse", 1):
        got = next(b for b in back if b.cell == orig.cell)
        for field in dataclasses.fields(CellRecord):
            if field.metadata["kind"] == "vector":
                expected = getattr(orig, field.name)
                expected = np.full_like(getattr(got, field.name), np.nan) if expected is None \
                    else np.asarray(expected, dtype=float)  # fmt: skip
                np.testing.assert_array_equal(getattr(got, field.name), expected)
            elif field.name != "scenario":
                assert getattr(got, field.name) == getattr(orig, field.name) or (
                    isinstance(getattr(orig, field.name), float)
                    and math.isnan(getattr(orig, field.name))
                    and math.isnan(getattr(got, field.name))
                ), field.name
