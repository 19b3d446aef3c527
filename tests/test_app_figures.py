"""Tests of codesign.app (stored, maps, figures): designs rebuilt from a file, maps, figures."""

from __future__ import annotations

import itertools
import os
import signal
import time
import warnings
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import h5py
import numpy as np
import pytest
from matplotlib.image import imread
from test_seed000 import CELL_HI, CELL_LO, _whole_arm

from codesign import results
from codesign._runtime import interrupt as _interrupt
from codesign._runtime.signals import StopOnSignals
from codesign.app import figures, stored
from codesign.app import maps as app_maps
from codesign.errors import ModelError, RunInterrupted
from codesign.maps import gain_section
from codesign.nlp import NLPOptions, build_nlp
from codesign.objects import Ellipse
from codesign.results import FeasibilityRow, ResultsWriter
from codesign.scenario import CombinationSet, ForceStage

STUDY = Path(__file__).resolve().parents[1] / "studies" / "whole_arm_ellipse.toml"
SAMPLES = 12  # boundary samples of the stored object
LINK1_EDGES = (0.45, 0.625, 0.8)  # two cells along link1_length [m]


@pytest.fixture(scope="module")
def designed():
    model, problem, comb = _whole_arm()
    nlp = build_nlp(problem, NLPOptions(stability="criterion", omega0=900.0))
    result = nlp.solve(comb, CELL_LO, CELL_HI)
    assert result.success, result.message
    return model, comb, result


def _feasible(combination: int, cell: int) -> bool:
    """Hand-made outcome of a work unit: every 2nd combination in cell 0, every 3rd in cell 1."""
    return combination % (cell + 2) == 0


def _write(path: Path, designed, study_text: str | None = None) -> Path:
    """One object with its combinations and a 2-cell feasibility table, one design, one map."""
    model, comb, result = designed
    boundary = Ellipse(0.12, 0.08).sample(SAMPLES)  # centroid at the origin: the body frame
    pairs = np.array(list(itertools.permutations(range(SAMPLES), 2)))
    m, k = pairs.shape
    zeros = np.zeros((m, k))
    stage = ForceStage(
        feasible=np.ones(m, bool), status=np.full(m, "optimal"), reason=np.full(m, "feasible"),
        f_n=zeros + 5.0, f_t=zeros, forces=np.zeros((m, k, 2)), objective=np.full(m, 50.0),
        dn=zeros + 1e-3, slopes=zeros, pad_centres=np.zeros((m, k, 2)),
        approach=np.zeros((m, k, 2)), mu_eff=0.6,
    )  # fmt: skip
    cells = (2, 1, 1, 1, 1, 1)
    lower = np.array([[LINK1_EDGES[c], *CELL_LO[1:]] for c in range(2)])
    upper = np.array([[LINK1_EDGES[c + 1], *CELL_HI[1:]] for c in range(2)])
    with ResultsWriter(path, study_text or STUDY.read_text(), "whole_arm_ellipse") as out:
        out.write_object("ellipse", boundary, mass=comb.mass, inertia=comb.inertia,
                         pose=comb.pose, gravity=comb.gravity)  # fmt: skip
        out.write_combinations("ellipse", CombinationSet(pairs, np.ones(m, bool),
                                                         ("feasible",) * m), stage)  # fmt: skip
        out.start_feasibility(model, lower, upper, cells)
        out.append_feasibility(
            FeasibilityRow("ellipse", j, c, _feasible(j, c), "Solve_Succeeded")
            for j in range(m)
            for c in range(2)
        )
        out.write_design("best", result, model, scenario="ellipse", cell=0)
        gmap = gain_section(model, result.point, ("kps", "kds"), resolution=9)
        out.write_map("best_kps_kds", gmap, design="best")
        out.complete()
    return path


@pytest.fixture(scope="module")
def results_file(tmp_path_factory, designed) -> Path:
    return _write(tmp_path_factory.mktemp("figures") / "whole_arm.h5", designed)


# ---------------------------------------------------------------------------
# design_point
# ---------------------------------------------------------------------------


def test_design_point_rebuilds_the_grasp_and_its_linearisation_from_the_file_alone(
    results_file, designed
):
    model, comb, result = designed
    model2, point, shape = stored.design_point(results_file, "best")
    assert model2 is not model and model2.topology.name == "whole_arm_2r"
    assert model2.contact_law.describe() == model.contact_law.describe()
    original = result.point
    for name in ("q", "dims", "gains", "slopes", "gravity", "wrench", "tau_star"):
        np.testing.assert_allclose(getattr(point, name), getattr(original, name), rtol=1e-15)
    np.testing.assert_allclose(point.geometry.points, original.geometry.points, rtol=1e-15)
    np.testing.assert_allclose(point.geometry.curvature, original.geometry.curvature)
    assert (point.mass, point.inertia) == (comb.mass, comb.inertia)
    new, old = model2.linearize(point), model.linearize(original)
    for name in ("D", "Kp", "Kd", "A"):
        np.testing.assert_allclose(getattr(new, name), getattr(old, name), rtol=1e-12, atol=0)
    assert isinstance(shape, Ellipse) and (shape.a, shape.b) == (0.12, 0.08)


def test_design_point_refuses_a_file_whose_study_does_not_rebuild_the_design(tmp_path, designed):
    """A study TOML that no longer matches the stored design (another shear modulus)."""
    text = STUDY.read_text().replace("G = 0.5e6", "G = 0.6e6")
    assert text != STUDY.read_text()
    path = _write(tmp_path / "changed.h5", designed, text)
    with pytest.raises(ValueError, match="Kp rebuilt from the file differs"):
        stored.design_point(path, "best")
    model, _, _ = stored.design_point(path, "best", check=False)
    assert model.contact_law.G == 0.6e6
    with pytest.raises(ValueError, match="no design 'nope'"):
        stored.design_point(path, "nope")


# ---------------------------------------------------------------------------
# compute_map
# ---------------------------------------------------------------------------


def _tree(group: h5py.Group) -> dict:
    """Every dataset of a map group: dtype, shape, values, attributes, attached scale names."""
    out = {"attrs": {k: np.asarray(v).tolist() for k, v in group.attrs.items()}}
    for name, ds in group.items():
        attrs = {k: v for k, v in ds.attrs.items() if k not in ("DIMENSION_LIST", "REFERENCE_LIST")}
        scales = [[s.name.rsplit("/", 1)[-1] for s in dim.values()] for dim in ds.dims]
        out[name] = (ds.dtype.str, ds.shape, ds.compression, ds[()].tolist(), attrs, scales)
    return out


def test_compute_map_appends_a_map_that_reads_back_with_named_axes(
    tmp_path, results_file, designed
):
    model, _, result = designed
    path = tmp_path / "append.h5"
    path.write_bytes(results_file.read_bytes())
    ranges = [(-300.0, 300.0), (-80.0, 80.0)]
    name = app_maps.compute_map(path, "best", ("kpas", "kdas"), resolution=11, ranges=ranges)
    assert name == "best_kpas_kdas"
    # explicit ranges are kept as given; the map records the study's gain bounds of its axes
    bounds = ((-1e4, 1e4), (-100.0, 100.0))  # [control] kpas_max, kdas_max of the study
    expected = gain_section(model, result.point, ("kpas", "kdas"), ranges=ranges, resolution=11,
                            bounds=bounds)  # fmt: skip
    with warnings.catch_warnings():
        warnings.simplefilter("error", results.IncompleteResultsWarning)
        res = results.open(path)  # the status is untouched: still complete
    with res:
        assert res.status == "complete"
        view = res.maps[name]
        assert set(res.maps) == {"best_kps_kds", "best_kpas_kdas"}
        assert view.axes == ("kpas", "kdas") and view.design == "best"
        np.testing.assert_array_equal(view.values["kpas"], np.linspace(-300, 300, 11))
        np.testing.assert_array_equal(view.values["kdas"], np.linspace(-80, 80, 11))
        assert view.units["kpas"] == "N*m/rad" and view.units["kdas"] == "N*m*s/rad"
        assert view.units["margin"] == "1" and view.units["decay_rate"] == "1/s"
        np.testing.assert_allclose(view.margin, expected.margin, rtol=1e-12)
        np.testing.assert_allclose(view.decay_rate, expected.decay_rate, rtol=1e-12)
        ds = view.to_xarray()
    assert ds["margin"].dims == ("kpas", "kdas") and set(ds.coords) == {"kpas", "kdas"}
    # the same layout as ResultsWriter.write_map, dataset by dataset
    reference = tmp_path / "reference.h5"
    with ResultsWriter(reference, "", "reference") as out:
        out.write_map(name, expected, design="best")
        out.complete()
    with h5py.File(path) as a, h5py.File(reference) as b:
        stored, written = _tree(a["maps"][name]), _tree(b["maps"][name])
    assert stored["attrs"].pop("colour") == "region"  # what its figure colours (the default)
    assert stored == written


def test_compute_map_refuses_to_replace_a_map_unless_told(tmp_path, results_file):
    path = tmp_path / "again.h5"
    path.write_bytes(results_file.read_bytes())
    with pytest.raises(ValueError, match=r"already has /maps/best_kps_kds .*it is kept"):
        app_maps.compute_map(path, "best", ("kps", "kds"), resolution=5)
    with pytest.raises(ModelError, match=r"two different gains of design 'best'.*got kq,kds"):
        app_maps.compute_map(path, "best", ("kq", "kds"), resolution=5)
    with pytest.raises(ValueError, match="axes must be two gain names"):
        app_maps.compute_map(path, "best", ("kps",), resolution=5)
    name = app_maps.compute_map(path, "best", ("kps", "kds"), resolution=5, overwrite=True)
    with results.open(path) as res:
        assert res.maps[name].margin.shape == (5, 5)


def test_a_map_whose_command_was_signalled_meanwhile_is_not_stored(tmp_path, results_file):
    path = tmp_path / "signalled.h5"
    path.write_bytes(results_file.read_bytes())
    with StopOnSignals("map"):  # as codesign map has them, from its start
        os.kill(os.getpid(), signal.SIGTERM)  # e.g. while the map was being computed
        time.sleep(0.01)
        with pytest.raises(RunInterrupted, match=r"stopped on SIGTERM; .* is unchanged"):
            app_maps.compute_map(path, "best", ("kps", "kds"), resolution=5, name="late")
    _interrupt.clear()
    assert path.read_bytes() == results_file.read_bytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["signalled.h5"]


def test_a_stored_map_reads_back_as_the_gain_map_that_was_written(results_file, designed):
    model, _, result = designed
    written = gain_section(model, result.point, ("kps", "kds"), resolution=9)
    with results.open(results_file) as res:
        gmap = figures.gain_map_from_view(res.maps["best_kps_kds"])
    assert gmap.axes == written.axes and gmap.units == written.units
    for field in ("margin", "certified", "decay_rate", "alpha", "beta", "gamma", "delta", "gains"):
        np.testing.assert_array_equal(getattr(gmap, field), getattr(written, field))
    for a, b in zip(gmap.robustness, written.robustness, strict=True):
        assert (a.gain, a.value, a.extent, a.certified, a.stable) == (
            b.gain, b.value, b.extent, b.certified, b.stable
        )  # fmt: skip


# ---------------------------------------------------------------------------
# coverage and figures
# ---------------------------------------------------------------------------


def test_cell_coverage_counts_the_feasible_combinations_of_each_cell(results_file):
    m = SAMPLES * (SAMPLES - 1)
    with results.open(results_file) as res:
        cov = figures.cell_coverage(res.feasibility, "ellipse")
        both = figures.cell_coverage(res.feasibility)
    expected = [sum(_feasible(j, c) for j in range(m)) for c in range(2)]
    assert expected == [66, 44]
    np.testing.assert_array_equal(cov.counts.reshape(-1), expected)
    assert cov.shape == (2, 1, 1, 1, 1, 1) and cov.best == (0, 0, 0, 0, 0, 0)
    np.testing.assert_allclose(cov.centres[0], [0.5375, 0.7125])
    assert cov.complete.all() and both.scenario == "" and np.array_equal(both.counts, cov.counts)


def test_sweep_values_frame_the_certified_interval_centred_on_zero(designed):
    model, _, result = designed
    v = figures.sweep_values(model, result.point, "kpas", n=101)
    assert v.size == 101 and v[0] == -v[-1]
    # the certified kpas interval of this design is about [-161, 153] N·m/rad
    assert 200 < v[-1] < 300


@pytest.mark.slow
def test_write_figures_writes_non_empty_png_and_pdf_for_everything_stored(tmp_path, results_file):
    paths = figures.write_figures(results_file, tmp_path / "figs")
    stems = ["map_best_kps_kds", "design_best_grasp", "design_best_sweep_kpas",
             "coverage_ellipse", "regions_ellipse"]  # fmt: skip
    assert [p.name for p in paths] == [f"{s}.{f}" for s in stems for f in ("png", "pdf")]
    for p in paths:
        data = p.read_bytes()
        assert len(data) > 5000, p
        assert data.startswith(b"\x89PNG" if p.suffix == ".png" else b"%PDF"), p
    image = imread(paths[0])
    assert image.shape[0] > 400 and image.shape[1] > 600  # 150 dpi of a 6.8 × 4.8 in figure
    assert np.ptp(image[..., :3]) > 0.5  # not blank


def test_write_figures_rejects_unknown_formats(tmp_path, results_file):
    with pytest.raises(ValueError, match="formats must name image formats"):
        figures.write_figures(results_file, tmp_path, formats=("png", "docx"))
    with pytest.raises(ValueError, match="dpi must be > 0"):
        figures.write_figures(results_file, tmp_path, dpi=0)


def test_a_design_without_an_object_group_takes_mass_from_D_and_loads_from_the_study(
    tmp_path, designed
):
    """Without /object/<scenario>: mass and inertia from D's diagonal, loads from [loads]."""
    model, comb, result = designed
    path = tmp_path / "bare.h5"
    with ResultsWriter(path, STUDY.read_text(), "bare") as out:
        out.write_design("best", result, model)
        out.complete()
    _, point, shape = stored.design_point(path, "best")
    assert point.mass == pytest.approx(comb.mass, rel=1e-15)
    assert point.inertia == pytest.approx(comb.inertia, rel=1e-15)
    np.testing.assert_allclose(point.gravity, [0.0, -9.81], rtol=1e-15)
    np.testing.assert_array_equal(point.wrench, np.zeros(3))
    assert isinstance(shape, Ellipse)  # the study's only object
    np.testing.assert_allclose(point.tau_star, result.point.tau_star, rtol=1e-15)


def test_map_verb_with_unknown_gains_exits_2_with_one_line(tmp_path, results_file, capsys):
    from codesign.cli import main

    path = tmp_path / "copy.h5"
    path.write_bytes(results_file.read_bytes())
    assert main(["map", str(path), "--design", "best", "--axes", "foo,bar"]) == 2
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    assert "one of kps, kpas, kds, kdas; got foo,bar" in err
