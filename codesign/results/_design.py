"""Contents of ``/designs/<id>`` and ``/maps/<name>``: what a design and a map store.

Private module of :mod:`codesign.results`, I/O only: :func:`fill_design` writes
a design's :class:`codesign.synthesis.DesignRecord` (its linearisation,
eigenvalues, contact state, pad placement, the per-contact data that rebuild
the object block of Kp without codesign (``results/README.md``) and the
classical grasp quality, all computed by :func:`codesign.synthesis.design_record`);
:func:`fill_dataset` writes a map (an ``xarray.Dataset``) with its axes as HDF5
dimension scales and NeXus ``NXdata`` attributes.

Import convention::

    import codesign as cds
    from codesign.results import ResultsWriter
"""

from __future__ import annotations

from typing import Any

import h5py
import numpy as np

from codesign.errors import ResultsError
from codesign.results import _layout as L
from codesign.stability import StabilityRecord

__all__ = ["check_dataset", "fill_dataset", "fill_design"]


def _residual_units(residual: np.ndarray, f_units) -> str:
    """Units of ``max |Q_i|``: those of the entry that is largest (``N`` if none is finite)."""
    r = np.abs(np.asarray(residual, dtype=float).reshape(-1))
    if r.size == 0 or not np.any(np.isfinite(r)):
        return "N"
    return f_units[int(np.nanargmax(r))]


def fill_design(g: h5py.Group, rec, result, model, simulation, scenario: str,
                combination: int, cell: int, objective_units: str = "1") -> None:  # fmt: skip
    """Write a design into the empty group ``g``."""
    topo, point = model.topology, result.point
    g.attrs.update(
        {"success": bool(result.success), "status": str(result.status),
         "message": str(result.message), "scenario": scenario, "combination": combination,
         "cell": cell, "topology": topo.name, "controller": model.controller.structure}
    )  # fmt: skip
    q_units, f_units = L.coordinate_units(topo), L.force_units(topo)
    names = L.coordinate_names(topo)
    gain_names = model.controller.gain_names
    L.scale(g, "dimension", np.array(topo.dimension_names, dtype=str), "")
    L.scale(g, "gain", np.array(gain_names, dtype=str), "")
    L.scale(g, "coordinate", np.array(names, dtype=str), "")
    L.scale(g, "generalised_force", np.array(names, dtype=str), "")
    L.scale(g, "joint", np.array(topo.joint_names, dtype=str), "")
    L.scale(g, "mode", np.arange(2 * len(names)), "1")
    L.put(g, "dimension_names", np.array(topo.dimension_names, dtype=str), "",
          dims=("dimension",))  # fmt: skip
    L.put(g, "dims", point.dims, [d.unit for d in topo.dimensions], dims=("dimension",),
          components=topo.dimension_names)  # fmt: skip
    L.put(g, "gain_names", np.array(gain_names, dtype=str), "", dims=("gain",))
    L.put(g, "gains", point.gains, rec.gain_units, dims=("gain",), components=gain_names)
    L.put(g, "coordinate_names", np.array(names, dtype=str), "", dims=("coordinate",))
    L.put(g, "q", point.q, q_units, dims=("coordinate",), components=names)
    L.put(g, "tau_star", rec.tau_star, f_units[3:], dims=("joint",),
          components=topo.joint_names)  # fmt: skip
    rows = {"row_units": list(f_units), "column_units": list(q_units)}
    matrix = ("generalised_force", "coordinate")
    for key, value, factor in (("D", rec.D, "s^2"), ("Kp", rec.Kp, ""), ("Kd", rec.Kd, "s")):
        L.put(g, key, value, L.matrix_units(f_units, q_units, factor), dims=matrix, **rows)
    L.put(g, "eigenvalues", rec.eigenvalues, "1/s", dims=("mode",))
    L.put(g, "equilibrium_residual", rec.residual, f_units, dims=("generalised_force",),
          components=names)  # fmt: skip
    for f in StabilityRecord.fields():
        value = getattr(result, f.name)
        if f.name == "certified":
            value = bool(result.success and value)  # a verdict: only of a solution
        L.put(g, f.name, value if f.metadata["kind"] == "bool" else float(value),
              f.metadata["units"])  # fmt: skip
    L.put(g, "solve_time", float(result.solve_time), "s")
    L.put(g, "residual", float(result.residual), _residual_units(rec.residual, f_units))
    L.put(g, "objective", float(result.objective), objective_units)
    L.put(g, "iterations", int(result.iterations), "1")
    _fill_contacts(g.create_group("contacts"), rec, point, model)
    _fill_quality(g, rec)
    if simulation is not None:
        _fill_simulation(g.create_group("simulation"), simulation, names, q_units, topo.pad_names)


def _fill_quality(g: h5py.Group, rec) -> None:
    """Force closure and the Ferrari–Canny ε of the stored contacts (body frame, law's μ)."""
    mu, note = rec.mu, rec.quality_note
    L.put(g, "force_closure", bool(rec.force_closure), "1", mu=mu, message=note)
    L.put(g, "epsilon", float(rec.epsilon), "1", mu=mu, message=note)
    L.put(g, "epsilon_torque_scale", float(rec.epsilon_torque_scale), "m")


def _fill_contacts(g: h5py.Group, rec, point, model) -> None:
    """Write the per-contact table."""
    state = rec.state
    law = model.contact_law
    g.attrs["pad_names"] = list(model.topology.pad_names)
    for key, value in law.describe().items():
        g.attrs["law" if key == "law" else f"law_{key}"] = value
    g.attrs["frame"] = "point, normal, sample_point, sample_normal: object body frame; rest: world"
    k = np.asarray(state.dn).reshape(-1).shape[0]
    L.scale(g, "contact", np.arange(k), "1")
    L.scale(g, "xy", ("x", "y"), "")
    L.scale(g, "force_component", ("f_t", "f_n"), "")
    L.scale(g, "displacement_component", ("dt", "dn"), "")
    per, vec = ("contact",), ("contact", "xy")
    L.put(g, "point", rec.points, "m", dims=vec)
    L.put(g, "normal", rec.normals, "1", dims=vec)
    L.put(g, "sample_point", point.geometry.points, "m", dims=vec)
    L.put(g, "sample_normal", point.geometry.normals, "1", dims=vec)
    L.put(g, "curvature", rec.curvature, "1/m", dims=per)
    L.put(g, "radius_of_curvature", rec.radius_of_curvature, "m", dims=per)
    L.put(g, "pad_radius", rec.pad_radii, "m", dims=per)
    L.put(g, "effective_radius", rec.effective_radius, "m", dims=per)
    L.put(g, "pad_centre", rec.pad_centres, "m", dims=vec)
    L.put(g, "dn", state.dn, "m", dims=per)
    L.put(g, "dt", state.dt, "m", dims=per)
    L.put(g, "c", point.slopes, "1", dims=per)
    L.put(g, "f_n", state.f_n, "N", dims=per)
    L.put(g, "f_t", state.f_t, "N", dims=per)
    L.put(g, "force", state.forces, "N", dims=vec)
    L.put(g, "contact_normal", state.normals, "1", dims=vec)
    L.put(g, "tangent", state.tangents, "1", dims=vec)
    L.put(g, "stiffness", rec.stiffness, "N/m", rows="f_t, f_n", columns="dt, dn",
          dims=("contact", "force_component", "displacement_component"))  # fmt: skip


def _fill_simulation(g: h5py.Group, sim, names, q_units, pad_names) -> None:
    g.attrs["message"] = str(sim.message)
    L.scale(g, "coordinate", np.array(names, dtype=str), "")
    L.scale(g, "contact", np.arange(len(pad_names)), "1")
    L.put(g, "verdict", str(sim.verdict), "")
    L.put(g, "rate", float(sim.rate), "1/s")
    L.put(g, "predicted_rate", float(sim.predicted_rate), "1/s")
    L.put(g, "success", bool(sim.success), "1")
    L.put(g, "wall_time", float(sim.wall_time), "s")
    L.put(g, "horizon_needed", float(getattr(sim, "horizon_needed", np.nan)), "s")
    L.put(g, "reason", str(getattr(sim, "reason", "")), "")
    L.put(g, "perturbation", sim.perturbation, q_units, dims=("coordinate",), components=names)
    L.scale(g, "t", np.asarray(sim.t, dtype=float), "s")
    traj, pads = ("t", "coordinate"), ("t", "contact")
    L.put(g, "q", sim.q, q_units, dims=traj, components=names)
    L.put(g, "qd", sim.qd, [f"{u}/s" for u in q_units], dims=traj, components=names)
    L.put(g, "dn", sim.dn, "m", dims=pads, components=pad_names)
    L.put(g, "slipping", np.asarray(sim.slipping, dtype=bool), "1", dims=pads,
          components=pad_names)  # fmt: skip


def _scales(dataset) -> list[str]:
    """The dataset's dimension coordinates (1-D, named after their dimension)."""
    return [str(n) for n, c in dataset.coords.items() if c.dims == (n,)]


def check_dataset(dataset, owner: str = "write_map") -> None:
    """A map's ``xarray.Dataset`` can be stored: every array on its axes, with units.

    Raises
    ------
    codesign.errors.ResultsError
        ``dataset`` is not an ``xarray.Dataset``, has a coordinate that is not an
        axis, an array lies on a dimension without a coordinate or has no str
        ``units`` attribute, or the ``axes``
        attribute does not name the dimension coordinates.
    """
    import xarray as xr

    if not isinstance(dataset, xr.Dataset):
        raise ResultsError(f"{owner}: expected an xarray.Dataset, got {type(dataset).__name__}")
    axes = _scales(dataset)
    extra = [str(n) for n in dataset.coords if n not in axes]
    if extra:
        raise ResultsError(f"{owner}: coordinates {extra} are not axes (1-D, named after their "
                           "dimension); store them as data variables")  # fmt: skip
    for name, a in (*dataset.coords.items(), *dataset.data_vars.items()):
        if any(dim not in axes for dim in a.dims):
            raise ResultsError(f"{owner}: {name!r} has axes {a.dims}, the scales are {axes}")
        if not isinstance(a.attrs.get("units"), str):
            raise ResultsError(f"{owner}: {name!r} has no str 'units' attribute")
    named = list(dataset.attrs.get("axes", ()))
    if sorted(named) != sorted(axes):
        raise ResultsError(f"{owner}: the dataset's 'axes' attribute {named} must name {axes}")


def _units(u: str) -> str:
    return "1" if u == "-" else u  # codesign.maps writes "-" for dimensionless


SIGNAL = "margin"
"""The NeXus signal of a map or region map: the criterion margin."""


def fill_dataset(g: h5py.Group, dataset, **attrs: Any) -> None:
    """Write a map's ``xarray.Dataset`` (see :func:`check_dataset`) into the empty group ``g``.

    The dataset's attributes (then ``attrs``) become group attributes; its
    dimension coordinates become HDF5 dimension scales, and every data
    variable has them attached (xarray's h5netcdf engine, h5web and HDFView
    show named axes). The group is a NeXus ``NXdata``: ``signal`` (the margin,
    else the first array on the grid), ``axes`` (the dataset's), ``<axis>_indices``
    and ``auxiliary_signals`` (the other float arrays on the grid).
    """
    for key, value in {**dataset.attrs, **attrs}.items():
        g.attrs[key] = list(value) if isinstance(value, tuple | list) else value
    scales = _scales(dataset)
    for name in scales:
        c = dataset.coords[name]
        L.scale(g, name, np.asarray(c.values), _units(c.attrs["units"]))
    arrays = [(str(n), a) for n, a in dataset.data_vars.items()]
    for name, a in arrays:
        L.put(g, name, np.asarray(a.values), _units(a.attrs["units"]), dims=a.dims)
    axes = [str(x) for x in dataset.attrs.get("axes", ())]
    grid = [(n, a) for n, a in arrays if list(a.dims) == axes]
    if not grid:
        return
    signal = next((n for n, _ in grid if n == SIGNAL), grid[0][0])
    g.attrs["NX_class"] = "NXdata"
    g.attrs["signal"] = signal
    for i, axis in enumerate(axes):
        g.attrs[f"{axis}_indices"] = i
    others = [n for n, a in grid if n != signal and a.dtype.kind == "f"]
    if others:
        g.attrs["auxiliary_signals"] = others
