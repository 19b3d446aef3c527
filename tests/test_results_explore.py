"""Tests of exploring a results file without codesign: named axes in xarray, units that
pint parses, NeXus attributes for h5web/silx, the CSV export, the designs' classical
quality, and files of the 1.0 layout."""

from __future__ import annotations

import csv
import math
from dataclasses import replace
from pathlib import Path

import h5py
import numpy as np
import pytest
import test_results as T

import gripper_topologies
from codesign import results
from codesign.contact import HertzWalton
from codesign.model import ContactGeometry, GraspModel, GraspPoint
from codesign.results import ResultsWriter

xr = pytest.importorskip("xarray")
pytest.importorskip("h5netcdf")
pint = pytest.importorskip("pint")
UREG = pint.UnitRegistry()


class _RegionStub:
    """A grasp-region map on a 5 × 5 grid of contact positions (the writer's interface)."""

    s = np.arange(5) / 5

    def to_dataset(self):
        grid = ("s1", "s2")
        margin = np.add.outer(self.s, self.s) - 0.5
        margin[0, 0] = np.nan  # no NLP solve there
        feasible = np.nan_to_num(margin) > 0
        status = np.where(feasible, "Solve_Succeeded", "Unreachable")
        return xr.Dataset(
            {
                "feasible": (grid, feasible, {"units": "1"}),
                "margin": (grid, margin, {"units": "1"}),
                "decay_rate": (grid, 2.0 * margin, {"units": "1/s"}),
                "status": (grid, status, {"units": ""}),
                "s1_feasible": (("s1",), feasible.any(axis=1), {"units": "1"}),
            },
            coords={"s1": ("s1", self.s, {"units": "1"}), "s2": ("s2", self.s, {"units": "1"})},
            attrs={"axes": grid, "object": "ellipse"},
        )


@pytest.fixture(scope="module")
def run_file(tmp_path_factory) -> Path:
    """An uninterrupted run of test_results' study, with a region map appended."""
    path = T._uninterrupted(tmp_path_factory.mktemp("explore") / "run.h5")
    results.append_region_map(path, "ellipse_regions", _RegionStub())
    return path


def _groups(path: Path) -> list[str]:
    out = []
    with h5py.File(path, "r") as f:
        f.visititems(lambda name, obj: out.append(name) if isinstance(obj, h5py.Group) else None)
    return out


# ---------------------------------------------------------------------------
# named axes
# ---------------------------------------------------------------------------


def test_every_group_opens_in_xarray_with_named_dimensions_and_no_phony_ones(run_file):
    groups = _groups(run_file)
    assert {"object/ellipse", "combinations/plate", "feasibility", "feasibility/edges",
            "feasibility/ellipse", "designs/arm", "designs/arm/contacts",
            "designs/rectangle/simulation", "maps/arm_kpas_kdas",
            "regions/ellipse_regions"} <= set(groups)  # fmt: skip
    for group in groups:
        # without phony_dims, h5netcdf refuses any dataset axis that has no dimension scale
        with xr.open_dataset(run_file, group=group, engine="h5netcdf") as ds:
            assert not [d for d in ds.dims if "phony" in str(d)], group
            for name, var in ds.variables.items():
                assert all(d in ds.coords for d in var.dims), (group, name, var.dims)


def _open(path, group):
    with xr.open_dataset(path, group=group, engine="h5netcdf") as ds:
        return ds.load()


def test_objects_and_combinations_have_sample_combination_contact_and_xy_axes(run_file):
    boundary, kwargs = T._objects()["ellipse"]
    ds = _open(run_file, "object/ellipse")
    assert ds["points"].dims == ("sample", "xy") and ds["kind"].dims == ("sample",)
    assert ds["xy"].values.tolist() == ["x", "y"]
    np.testing.assert_array_equal(ds["sample"].values, np.arange(12))
    assert ds["pose"].dims == ("pose_component",)
    assert ds["pose"].sel(pose_component="theta").item() == kwargs["pose"][2]
    assert ds["wrench_component"].values.tolist() == ["f_x", "f_y", "m_z"]
    np.testing.assert_array_equal(ds["normals"].sel(sample=3).values, boundary.normals[3])
    combos, _ = T._combination_tables("plate")
    ds = _open(run_file, "combinations/plate")
    assert ds["indices"].dims == ("combination", "contact")
    assert ds["forces"].dims == ("combination", "contact", "xy")
    assert ds["force_status"].dims == ("combination",)
    np.testing.assert_array_equal(ds["combination"].values, np.arange(T.M_COMBOS["plate"]))
    np.testing.assert_array_equal(ds["indices"].sel(contact=1).values, combos.indices[:, 1])


def test_feasibility_tables_have_combination_cell_dimension_and_contact_axes(run_file):
    topo = T.FIXTURE.topology
    lower, _, edges = T._cells()
    ds = _open(run_file, "feasibility")
    assert ds["cell_lower"].dims == ("cell", "dimension")
    assert tuple(ds["dimension"].values) == topo.dimension_names
    np.testing.assert_array_equal(ds["cell"].values, np.arange(math.prod(T.CELLS)))
    np.testing.assert_array_equal(ds["cell_lower"].sel(dimension="pad2_y").values, lower[:, 3])
    ds = _open(run_file, "feasibility/edges")
    for d, name in enumerate(topo.dimension_names):
        assert ds[name].dims == (name,)
        np.testing.assert_allclose(ds[name].values, edges[d], rtol=0, atol=1e-15)
    ds = _open(run_file, "feasibility/ellipse")
    assert ds["margin"].dims == ("combination", "cell")
    assert ds["dims"].dims == ("combination", "cell", "dimension")
    assert ds["f_n"].dims == ("combination", "cell", "contact")
    assert ds["gains"].dims == ("combination", "cell", "gain") and ds.sizes["gain"] == 0
    assert ds["tau_star"].dims == ("combination", "cell", "joint") and ds.sizes["joint"] == 0
    row = T._rows("ellipse", 4)[5]
    assert ds["margin"].sel(combination=4, cell=5).item() == row.margin
    assert ds["dims"].sel(combination=4, cell=5, dimension="pad1_y").item() == row.dims[1]


def test_designs_have_gain_dimension_coordinate_joint_and_contact_axes(run_file):
    model, result, _ = T._designs()["arm"]
    ds = _open(run_file, "designs/arm")
    assert tuple(ds["gain"].values) == ("kps", "kpas", "kds", "kdas")
    assert tuple(ds["dimension"].values) == model.topology.dimension_names
    assert tuple(ds["coordinate"].values) == ("dx", "dy", "theta", "shoulder", "elbow")
    assert tuple(ds["joint"].values) == ("shoulder", "elbow")
    assert ds["gains"].dims == ("gain",) and ds["dims"].dims == ("dimension",)
    assert ds["q"].dims == ("coordinate",) and ds["tau_star"].dims == ("joint",)
    assert ds["Kp"].dims == ("generalised_force", "coordinate")
    assert ds["equilibrium_residual"].dims == ("generalised_force",)
    assert ds["eigenvalues"].dims == ("mode",) and ds.sizes["mode"] == 10
    assert ds["gains"].sel(gain="kdas").item() == result.gains[3]
    assert ds["q"].sel(coordinate="theta").item() == result.point.q[2]
    lin = model.linearize(result.point)
    picked = ds["Kp"].sel(generalised_force="theta", coordinate="elbow").item()
    np.testing.assert_allclose(picked, lin.Kp[2, 4], rtol=1e-12)
    ds = _open(run_file, "designs/arm/contacts")
    assert ds["point"].dims == ("contact", "xy") and ds["f_n"].dims == ("contact",)
    assert ds["stiffness"].dims == ("contact", "force_component", "displacement_component")
    assert ds["force_component"].values.tolist() == ["f_t", "f_n"]
    assert ds["displacement_component"].values.tolist() == ["dt", "dn"]
    sim = T._designs()["rectangle"][2]
    ds = _open(run_file, "designs/rectangle/simulation")
    assert ds["q"].dims == ("t", "coordinate") and ds["slipping"].dims == ("t", "contact")
    np.testing.assert_array_equal(ds["t"].values, sim.t)
    np.testing.assert_array_equal(ds["q"].sel(coordinate="dx").values, sim.q[:, 0])


def test_maps_and_region_maps_keep_their_gain_and_position_axes(run_file):
    ds = _open(run_file, "maps/arm_kpas_kdas")
    assert ds["margin"].dims == ("kpas", "kdas")
    ds = _open(run_file, "regions/ellipse_regions")
    assert ds["margin"].dims == ("s1", "s2") and ds["s1_feasible"].dims == ("s1",)
    np.testing.assert_array_equal(ds["s2"].values, _RegionStub.s)


# ---------------------------------------------------------------------------
# units
# ---------------------------------------------------------------------------


def _every_units(path: Path):
    out = {}
    with h5py.File(path, "r") as f:

        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                unit = obj.attrs.get("entry_units", obj.attrs.get("units"))
                if isinstance(unit, np.ndarray):
                    unit = np.broadcast_to(np.array([str(u) for u in unit.flat],
                                                    dtype=object).reshape(unit.shape),
                                           obj.shape)  # fmt: skip
                out[name] = unit

        f.visititems(visit)
    return out


def test_every_units_attribute_parses_with_pint_entry_by_entry(run_file):
    units = _every_units(run_file)
    n_parsed = 0
    for unit in units.values():
        for u in [unit] if isinstance(unit, str) else set(unit.flat):
            if u == "":  # labels and strings
                continue
            UREG.parse_units(u)
            n_parsed += 1
    assert n_parsed > 200
    q = units["designs/arm/q"]
    assert q.tolist() == ["m", "m", "rad", "rad", "rad"]
    assert units["designs/arm/gains"].tolist() == ["N*m/rad", "N*m/rad", "N*m*s/rad", "N*m*s/rad"]
    assert units["designs/arm/contacts/f_n"] == "N"  # shared by every entry: one string
    assert units["object/ellipse/pose"].tolist() == ["m", "m", "rad"]
    assert units["designs/arm/residual"] in ("N", "N*m")
    # a table's per-entry units run along its last axis
    assert units["feasibility/ellipse/dims"] == "m"


def _dim(unit: str):
    return UREG.parse_units(unit).dimensionality


def test_matrix_units_are_the_physical_units_of_each_entry(run_file):
    units = _every_units(run_file)
    D, Kp, Kd = (units[f"designs/arm/{k}"] for k in ("D", "Kp", "Kd"))
    assert D.shape == Kp.shape == (5, 5)
    assert _dim(D[0, 0]) == _dim("kg")  # translation: a mass
    assert _dim(D[2, 2]) == _dim("kg*m^2/rad")  # rotation: an inertia per radian
    assert _dim(D[0, 3]) == _dim("kg*m/rad")
    assert _dim(Kp[0, 0]) == _dim("N/m") and _dim(Kp[2, 4]) == _dim("N*m/rad")
    assert _dim(Kp[2, 0]) == _dim("N")  # a moment per metre
    assert _dim(Kd[3, 3]) == _dim("N*m*s/rad")
    # the qd of the simulation is in coordinate units per second
    assert units["designs/rectangle/simulation/qd"][0].tolist() == ["m/s", "m/s", "rad/s"]


def test_units_read_back_per_entry_and_through_xarray(run_file):
    with results.open(run_file) as res:
        assert res.units("designs/arm/q") == ("m", "m", "rad", "rad", "rad")
        assert res.units("designs/arm/margin") == "1"
        kp = res.units("designs/arm/Kp")
        assert len(kp) == 5 and kp[0][0] == "N/m" and kp[2][2] == "N*m/rad"
        with pytest.raises(ValueError, match="no dataset"):
            res.units("designs/arm/nope")
    ds = _open(run_file, "designs/arm")
    assert list(ds["q"].attrs["entry_units"]) == ["m", "m", "rad", "rad", "rad"]
    assert "units" not in ds["q"].attrs  # every units attribute is one string (layout 1.3)
    assert ds["decay_rate"].attrs["units"] == "1/s"


# ---------------------------------------------------------------------------
# NeXus
# ---------------------------------------------------------------------------


def _text(value):
    if isinstance(value, np.ndarray):
        return [_text(v) for v in value.tolist()]
    return value.decode() if isinstance(value, bytes) else value


def test_maps_and_region_maps_are_nexus_nxdata_with_the_margin_as_signal(run_file):
    with h5py.File(run_file, "r") as f:
        assert f.attrs["NX_class"] == "NXroot"
        for parent, name, axes in (("maps", "arm_kpas_kdas", ["kpas", "kdas"]),
                                   ("regions", "ellipse_regions", ["s1", "s2"])):  # fmt: skip
            assert f[parent].attrs["NX_class"] == "NXcollection"
            g = f[parent][name]
            assert g.attrs["NX_class"] == "NXdata" and g.attrs["signal"] == "margin"
            assert _text(g.attrs["axes"]) == axes
            for i, axis in enumerate(axes):
                assert int(g.attrs[f"{axis}_indices"]) == i
                assert g[axis].shape == (g["margin"].shape[i],)
            aux = _text(g.attrs["auxiliary_signals"])
            assert "decay_rate" in aux and "margin" not in aux
            assert all(g[a].shape == g["margin"].shape for a in aux)
        # the default chain leads a NeXus viewer from the root to a plottable map
        target = f[f.attrs["default"]]
        assert target.attrs["NX_class"] == "NXcollection"
        assert target[target.attrs["default"]].attrs["NX_class"] == "NXdata"
    with results.open(run_file) as res:  # the views' attrs stay free of the NeXus bookkeeping
        attrs = res.maps["arm_kpas_kdas"].attrs
        assert "signal" not in attrs and "kpas_indices" not in attrs and "gains" in attrs
        assert "NX_class" not in res.regions["ellipse_regions"].attrs


# ---------------------------------------------------------------------------
# CSV export
# ---------------------------------------------------------------------------


def _read_csv(path: Path) -> tuple[list[str], list[dict[str, str]]]:
    with path.open(newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        return list(reader.fieldnames), list(reader)


def _float(cell: str) -> float:
    return math.nan if cell == "" else float(cell)


def test_csv_export_round_trips_the_feasibility_tables(run_file, tmp_path):
    paths = results.export_csv(run_file, tmp_path / "tables")
    assert [p.name for p in paths] == ["run_feasibility.csv", "run_designs.csv"]
    header, rows = _read_csv(paths[0])
    assert header[:5] == ["object", "combination", "cell", "sample_pad1", "sample_pad2"]
    for column in ("margin [1]", "decay_rate [1/s]", "solve_time [s]", "pad1_x [m]",
                   "pad2_y_lower [m]", "dn_pad1 [m]", "f_t_pad2 [N]", "c_pad1 [1]",
                   "reach_residual [m]", "status", "message", "feasible"):  # fmt: skip
        assert column in header, column
    n_cells = math.prod(T.CELLS)
    assert len(rows) == sum(T.M_COMBOS.values()) * n_cells
    lower, upper, _ = T._cells()
    with h5py.File(run_file, "r") as f:
        for row in rows:
            name, j, c = row["object"], int(row["combination"]), int(row["cell"])
            g = f["feasibility"][name]
            picks = f["combinations"][name]["indices"][j]
            assert [int(row["sample_pad1"]), int(row["sample_pad2"])] == picks.tolist()
            assert float(row["s_pad2 [1]"]) == f["object"][name]["s"][picks[1]]
            assert float(row["pad1_y_upper [m]"]) == upper[c, 1]
            assert float(row["pad2_x_lower [m]"]) == lower[c, 2]
            assert row["feasible"] == ("true" if g["feasible"][j, c] else "false")
            assert row["status"] == g["status"].asstr()[j, c]
            assert row["message"] == g["message"].asstr()[j, c]
            assert int(row["iterations [1]"]) == g["iterations"][j, c]
            for column, ds in (("margin [1]", "margin"), ("decay_rate [1/s]", "decay_rate"),
                               ("objective [1]", "objective")):  # fmt: skip
                assert float(row[column]) == g[ds][j, c]  # exact: floats are written in full
            for i, pad in enumerate(("pad1", "pad2")):
                np.testing.assert_array_equal(_float(row[f"f_t_{pad} [N]"]), g["f_t"][j, c, i])
                assert float(row[f"dn_{pad} [m]"]) == g["dn"][j, c, i]
            dims = [float(row[f"{d} [m]"]) for d in T.FIXTURE.topology.dimension_names]
            np.testing.assert_array_equal(dims, g["dims"][j, c])
    # NaN (f_t of the units stored without it) is an empty cell, never "nan"; every row has a status
    assert any(r["f_t_pad1 [N]"] == "" for r in rows)
    assert not any(v.lower() == "nan" for r in rows for v in r.values())
    assert all(r["status"] for r in rows)


def test_csv_export_of_an_interrupted_run_marks_the_units_not_computed(tmp_path):
    path = tmp_path / "stopped.h5"
    T._start_and_stop(path, n_chunks=2)  # plate's combinations only
    with pytest.warns(results.IncompleteResultsWarning):
        paths = results.export_csv(path, tmp_path)
    _, rows = _read_csv(paths[0])
    for row in rows:
        if row["object"] == "ellipse":
            assert row["done"] == "false" and row["status"] == results.NOT_COMPUTED
            assert row["margin [1]"] == "" and row["pad1_x [m]"] == ""
        else:
            assert row["done"] == "true" and row["status"] != results.NOT_COMPUTED
    _, designs = _read_csv(paths[1])
    assert designs == []


def test_csv_export_writes_one_row_per_design_with_units_in_the_headers(run_file, tmp_path):
    paths = results.export_csv(run_file, tmp_path)
    header, rows = _read_csv(paths[1])
    assert [r["id"] for r in rows] == ["arm", "curved", "rectangle"]  # by id
    for column in ("object", "success", "certified", "force_closure", "margin [1]",
                   "decay_rate [1/s]", "epsilon [1]", "link1_length [m]", "kps [N*m/rad]",
                   "kdas [N*m*s/rad]", "q_theta [rad]", "tau_star_elbow [N*m]", "f_n_pad1 [N]",
                   "pad2_y [m]", "simulation_verdict", "simulation_rate [1/s]"):  # fmt: skip
        assert column in header, column
    with results.open(run_file) as res:
        for row in rows:
            view = res.designs[row["id"]]
            assert row["object"] == view.scenario == "ellipse"
            assert row["success"] == ("true" if view.success else "false")
            assert row["force_closure"] == ("true" if view.force_closure else "false")
            assert float(row["margin [1]"]) == view.margin
            assert float(row["decay_rate [1/s]"]) == view.decay_rate
            assert float(row["epsilon [1]"]) == view.epsilon
            for name, value in zip(view.dimension_names, view.dims, strict=True):
                assert float(row[f"{name} [m]"]) == value
            np.testing.assert_array_equal(
                [float(row[f"f_n_{p} [N]"]) for p in view.contacts.pad_names], view.contacts.f_n
            )
            if view.topology == "fixture":  # the arm's columns are empty cells here
                assert row["kps [N*m/rad]"] == "" and row["link1_length [m]"] == ""
            else:
                assert float(row["kps [N*m/rad]"]) == view.gains[0]
                assert row["pad1_x [m]"] == ""
            sim = view.simulation
            assert row["simulation_verdict"] == ("" if sim is None else sim.verdict)


# ---------------------------------------------------------------------------
# classical quality of the designs
# ---------------------------------------------------------------------------


def _two_pad_design(mu: float, points, normals, r=0.01, delta=(6e-4, 9e-4)):
    """A fixture design with two flat contacts at body-frame ``points`` (outward ``normals``)."""
    law = HertzWalton(G=0.5e6, nu=0.47, mu=mu, b_n=1.0, b_t=0.01)
    model = GraspModel(gripper_topologies.load("fixture", k=2, pad_radius=r), law)
    p, nu = np.asarray(points, dtype=float), np.asarray(normals, dtype=float)
    centres = p + (r - np.asarray(delta))[:, None] * nu  # pad centre y = p + (r − δn) ν
    point = GraspPoint(
        q=np.zeros(3), dims=centres.reshape(-1), gains=np.zeros(0),
        geometry=ContactGeometry(points=p, normals=nu, curvature=[0.0, 0.0]),
        slopes=np.zeros(2), mass=0.5, inertia=1e-3,
    )  # fmt: skip
    point = replace(point, wrench=-model.equilibrium(point).object_residual)
    return model, T._result(model, point)


def _stored(tmp_path, model, result):
    path = tmp_path / "quality.h5"
    with ResultsWriter(path, "", "quality", overwrite=True) as out:
        out.write_design("d", result, model)
        out.complete()
    with results.open(path) as res:
        view = res.designs["d"]
    with h5py.File(path, "r") as f:
        units = {
            k: f[f"designs/d/{k}"].attrs["units"]
            for k in ("epsilon", "force_closure", "epsilon_torque_scale")
        }
    return view, units


@pytest.mark.parametrize("mu", [0.3, 0.8])
def test_epsilon_of_a_symmetric_two_contact_grasp_matches_the_friction_cone_closed_form(
    tmp_path, mu
):
    """Two opposed contacts p = (∓w, 0), outward ν = (∓1, 0), torques divided by L = w.

    The cone edges n ± μt with unit normal force give the wrenches (f_x, f_y, τ/w)
    (1, μ, −μ), (1, −μ, μ), (−1, −μ, −μ), (−1, μ, μ): a tetrahedron about the origin
    whose four faces all lie at distance μ/√(μ² + 2) (face A, B, C has the normal
    (B − A) × (C − A) = (4μ², −4μ, −4μ) and n·A = 4μ²).
    """
    w = 0.04
    model, result = _two_pad_design(mu, [[-w, 0.0], [w, 0.0]], [[-1.0, 0.0], [1.0, 0.0]])
    view, units = _stored(tmp_path, model, result)
    np.testing.assert_allclose(view.contacts.point, [[-w, 0.0], [w, 0.0]], rtol=0, atol=1e-12)
    assert view.force_closure is True
    np.testing.assert_allclose(view.epsilon_torque_scale, w, rtol=1e-12)
    np.testing.assert_allclose(view.epsilon, mu / math.sqrt(mu**2 + 2), rtol=1e-9)
    assert units == {"epsilon": "1", "force_closure": "1", "epsilon_torque_scale": "m"}


def test_force_closure_is_false_when_the_contact_line_leaves_both_friction_cones(tmp_path):
    """Contacts on adjacent faces, (−w, 0) and (0, w): the line joining them is 45° off
    both normals, outside cones of half-angle atan 0.3 ≈ 17°, so no closure and ε = 0."""
    w = 0.04
    model, result = _two_pad_design(0.3, [[-w, 0.0], [0.0, w]], [[-1.0, 0.0], [0.0, 1.0]])
    view, _ = _stored(tmp_path, model, result)
    assert view.force_closure is False and view.epsilon == 0.0


def test_the_studys_designs_store_closure_and_epsilon_beside_the_margin(run_file):
    from codesign.forces import grasp_quality

    with results.open(run_file) as res:
        for key, (model, _, _) in T._designs().items():
            view = res.designs[key]
            expected = grasp_quality(view.contacts.point, view.contacts.normal,
                                     model.contact_law.mu)  # fmt: skip
            assert view.force_closure == expected.force_closure
            assert view.epsilon == expected.epsilon
            assert np.isfinite(view.margin)
        assert res.designs["rectangle"].force_closure is True  # opposed flat faces, μ = 0.8


# ---------------------------------------------------------------------------
# files of the 1.0 layout
# ---------------------------------------------------------------------------

_NEW_SCALES = {"sample", "xy", "pose_component", "wrench_component", "combination", "contact",
               "dimension", "cell", "joint", "gain", "coordinate", "generalised_force", "mode",
               "force_component", "displacement_component"}  # fmt: skip
_OLD_MATRIX = {"D": "SI: row_units*s^2/column_units", "Kp": "SI: row_units/column_units",
               "Kd": "SI: row_units*s/column_units"}  # fmt: skip


def _to_layout_1_0(path: Path) -> None:
    """Rewrite a file in the documented 1.0 layout (results/README.md before 1.1).

    1.0 had dimension scales only in /maps and /regions, units as one string
    (a comma-separated list for mixed entries, ``SI: row_units…/column_units`` for
    D, Kp, Kd, ``SI (N or N*m)`` for the residual, ``SI (depends on the NLP
    objective)`` for objectives), no classical quality and no NeXus attributes.
    """
    with h5py.File(path, "r+") as f:
        f.attrs["format_version"] = "1.0"
        for key in ("NX_class", "default"):
            del f.attrs[key]
        for top in ("maps", "regions"):
            for key in ("NX_class", "default"):
                if top in f and key in f[top].attrs:
                    del f[top].attrs[key]
            for g in f[top].values() if top in f else ():
                for key in [k for k in g.attrs if k in ("NX_class", "signal", "auxiliary_signals")
                            or k.endswith("_indices")]:  # fmt: skip
                    del g.attrs[key]
        datasets, groups = [], []
        f.visititems(lambda n, o: (datasets if isinstance(o, h5py.Dataset) else groups).append(n))
        for name in datasets:
            top, base = name.split("/")[0], name.split("/")[-1]
            if top in ("maps", "regions"):
                continue
            ds = f[name]
            for key in ("DIMENSION_LIST", "REFERENCE_LIST", "CLASS", "NAME"):
                if key in ds.attrs:
                    del ds.attrs[key]
            unit = ds.attrs["entry_units"] if "entry_units" in ds.attrs else ds.attrs["units"]
            if "entry_units" in ds.attrs:
                del ds.attrs["entry_units"]
                ds.attrs["units"] = unit
            if top == "designs" and base in _OLD_MATRIX and name.count("/") == 2:
                ds.attrs["units"] = _OLD_MATRIX[base]
            elif top == "designs" and base == "residual":
                ds.attrs["units"] = "SI (N or N*m)"
            elif base == "objective" and top in ("designs", "feasibility"):
                ds.attrs["units"] = "SI (depends on the NLP objective)"
            elif isinstance(unit, np.ndarray):
                ds.attrs["units"] = ", ".join(str(u) for u in unit.flat)
        for name in datasets:
            top, base = name.split("/")[0], name.split("/")[-1]
            if top in ("maps", "regions"):
                continue
            parts = name.split("/")
            new_scale = base in _NEW_SCALES and not (top == "feasibility" and "edges" in parts)
            quality = top == "designs" and base in ("force_closure", "epsilon",
                                                    "epsilon_torque_scale")  # fmt: skip
            if new_scale or quality:
                del f[name]


@pytest.fixture(scope="module")
def old_file(run_file, tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("old") / "old.h5"
    path.write_bytes(run_file.read_bytes())
    _to_layout_1_0(path)
    return path


def test_a_file_of_the_1_0_layout_opens_with_its_values_and_no_quality(old_file, run_file):
    with h5py.File(old_file, "r") as f:  # the downgrade did produce the 1.0 layout
        assert "coordinate" not in f["designs/arm"] and "epsilon" not in f["designs/arm"]
        assert f["designs/arm/q"].attrs["units"] == "m, m, rad, rad, rad"
    with results.open(old_file) as old, results.open(run_file) as new:
        assert old.format_version == "1.0" and new.format_version == results.FORMAT_VERSION
        a, b = old.designs["arm"], new.designs["arm"]
        np.testing.assert_array_equal(a.Kp, b.Kp)
        np.testing.assert_array_equal(a.gains, b.gains)
        assert a.force_closure is None and math.isnan(a.epsilon)
        assert b.force_closure is not None and np.isfinite(b.epsilon)
        np.testing.assert_array_equal(old.feasibility["ellipse"].margin,
                                      new.feasibility["ellipse"].margin)  # fmt: skip
        for name in ("designs/arm/q", "designs/arm/gains", "designs/arm/Kp", "designs/arm/D",
                     "designs/arm/equilibrium_residual", "object/plate/wrench",
                     "feasibility/ellipse/dims", "designs/rectangle/simulation/qd"):  # fmt: skip
            assert old.units(name) == new.units(name), name
        assert old.units("designs/arm/residual") == "SI (N or N*m)"
        assert old.maps["arm_kpas_kdas"].attrs.keys() == new.maps["arm_kpas_kdas"].attrs.keys()


def test_a_file_of_the_1_0_layout_exports_the_same_tables_less_the_quality(
    old_file, run_file, tmp_path
):
    old = results.export_csv(old_file, tmp_path / "old")
    new = results.export_csv(run_file, tmp_path / "new")
    old_header, old_rows = _read_csv(old[0])
    new_header, new_rows = _read_csv(new[0])
    rename = {"objective [SI (depends on the NLP objective)]": "objective [1]"}
    assert [rename.get(h, h) for h in old_header] == new_header
    assert [list(r.values()) for r in old_rows] == [list(r.values()) for r in new_rows]
    old_header, old_rows = _read_csv(old[1])
    _, new_rows = _read_csv(new[1])
    for a, b in zip(old_rows, new_rows, strict=True):
        assert a["force_closure"] == "" and "epsilon [1]" not in a
        assert a["kps [N*m/rad]"] == b["kps [N*m/rad]"] and a["margin [1]"] == b["margin [1]"]


def test_resume_refuses_a_file_of_another_layout_version(tmp_path):
    path = tmp_path / "stopped.h5"
    T._start_and_stop(path, n_chunks=1)
    with h5py.File(path, "r+") as f:
        f.attrs["format_version"] = "1.0"
    with pytest.raises(ValueError, match=r"format_version '1\.0'.*another layout"):
        ResultsWriter.resume(path)


def test_a_file_of_the_1_2_layout_reads_its_per_entry_units(run_file, tmp_path):
    path = tmp_path / "v12.h5"
    path.write_bytes(run_file.read_bytes())
    with h5py.File(path, "r+") as f:  # 1.2 stored the per-entry array as `units`
        f.attrs["format_version"] = "1.2"
        moved = []

        def visit(name, obj):
            if isinstance(obj, h5py.Dataset) and "entry_units" in obj.attrs:
                moved.append(name)

        f.visititems(visit)
        for name in moved:
            unit = f[name].attrs["entry_units"]
            del f[name].attrs["entry_units"]
            f[name].attrs.create("units", unit, dtype=h5py.string_dtype())
    assert "designs/arm/q" in moved and "designs/arm/Kp" in moved
    with results.open(path) as old, results.open(run_file) as new:
        assert old.format_version == "1.2"
        for name in moved:
            assert old.units(name) == new.units(name), name
        assert old.units("designs/arm/q") == ("m", "m", "rad", "rad", "rad")
