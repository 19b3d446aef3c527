"""Contents of ``/designs/<id>`` and ``/maps/<name>``: what a design and a map store.

Private module of :mod:`codesign.results`. :func:`design_record` recomputes the
linearisation, eigenvalues, contact state and pad placement of a design from its
:class:`~codesign.model.GraspPoint`; :func:`fill_design` writes them with the
per-contact data that rebuild the object block of Kp without codesign
(``results/README.md``); :func:`fill_bundle` writes a map with its axes as HDF5
dimension scales.

Import convention::

    import codesign as cds
    from codesign.results import ResultsWriter
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import h5py
import numpy as np

from codesign._util import rotation
from codesign.errors import ResultsError
from codesign.results import _layout as L

__all__ = ["DesignRecord", "check_bundle", "design_record", "fill_bundle", "fill_design"]


@dataclass(frozen=True, eq=False)
class DesignRecord:
    """What the model says about a design (internal).

    ``D, Kp, Kd, A`` and ``residual`` of the linearisation, the
    :class:`~codesign.model.ContactState` at ``q*``, pad centres (k, 2) [m] and
    radii (k,) [m], the feed-forward torques and the gain units.
    """

    D: np.ndarray
    Kp: np.ndarray
    Kd: np.ndarray
    A: np.ndarray
    residual: np.ndarray
    state: object
    pad_centres: np.ndarray
    pad_radii: np.ndarray
    tau_star: np.ndarray
    gain_units: tuple[str, ...]


def design_record(result, model) -> DesignRecord:
    """Linearise the design's grasp point and evaluate its contacts and pads."""
    from codesign.maps import gain_units

    point = result.point
    lin = model.linearize(point)
    fk = model.kinematics.forward(q_g=point.q[3:], dims=point.dims)
    return DesignRecord(
        D=lin.D, Kp=lin.Kp, Kd=lin.Kd, A=lin.A, residual=lin.residual,
        state=model.contacts(point, point.q),
        pad_centres=np.array(fk["pad_centres"], dtype=float).reshape(2, model.k).T,
        pad_radii=np.array(fk["pad_radii"], dtype=float).reshape(-1),
        tau_star=model.balanced_tau(point), gain_units=gain_units(model),
    )  # fmt: skip


_SCALAR_UNITS = (
    ("alpha", "1/s^2"),
    ("beta", "1/s"),
    ("gamma", "1/s^2"),
    ("delta", "1/s"),
    ("margin", "1"),
    ("decay_rate", "1/s"),
    ("residual", "SI (N or N*m)"),
    ("solve_time", "s"),
    ("objective", "SI (depends on the NLP objective)"),
)


def fill_design(g: h5py.Group, rec: DesignRecord, result, model, simulation, scenario: str,
                combination: int, cell: int) -> None:  # fmt: skip
    """Write a design into the empty group ``g``."""
    topo, point = model.topology, result.point
    g.attrs.update(
        {"success": bool(result.success), "status": str(result.status),
         "message": str(result.message), "scenario": scenario, "combination": combination,
         "cell": cell, "topology": topo.name, "controller": model.controller.structure}
    )  # fmt: skip
    q_units, f_units = L.coordinate_units(topo), L.force_units(topo)
    names = L.coordinate_names(topo)
    L.put(g, "dimension_names", np.array(topo.dimension_names, dtype=str), "")
    L.put(g, "dims", point.dims, L.join_units(d.unit for d in topo.dimensions),
          components=topo.dimension_names)  # fmt: skip
    L.put(g, "gain_names", np.array(model.controller.gain_names, dtype=str), "")
    L.put(g, "gains", point.gains, L.join_units(rec.gain_units),
          components=model.controller.gain_names)  # fmt: skip
    L.put(g, "coordinate_names", np.array(names, dtype=str), "")
    L.put(g, "q", point.q, L.join_units(q_units), components=names)
    L.put(g, "tau_star", rec.tau_star, L.join_units(f_units[3:]), components=topo.joint_names)
    rows = {"row_units": list(f_units), "column_units": list(q_units)}
    L.put(g, "D", rec.D, "SI: row_units*s^2/column_units", **rows)
    L.put(g, "Kp", rec.Kp, "SI: row_units/column_units", **rows)
    L.put(g, "Kd", rec.Kd, "SI: row_units*s/column_units", **rows)
    L.put(g, "eigenvalues", np.linalg.eigvals(rec.A), "1/s")
    L.put(g, "equilibrium_residual", rec.residual, L.join_units(f_units), components=names)
    for key, unit in _SCALAR_UNITS:
        L.put(g, key, float(getattr(result, key)), unit)
    L.put(g, "certified", bool(result.certified), "1")
    L.put(g, "iterations", int(result.iterations), "1")
    _fill_contacts(g.create_group("contacts"), rec, point, model)
    if simulation is not None:
        _fill_simulation(g.create_group("simulation"), simulation, names, q_units, topo.pad_names)


def _fill_contacts(g: h5py.Group, rec: DesignRecord, point, model) -> None:
    state, radii = rec.state, rec.pad_radii
    rot, d = rotation(float(point.q[2])), point.q[:2]
    kappa = np.asarray(point.geometry.curvature, dtype=float)
    rho = np.full(kappa.shape, np.inf)
    rho[kappa > 0] = 1.0 / kappa[kappa > 0]
    r_eff = radii / (1.0 + radii * kappa)
    law = model.contact_law
    per_contact = zip(r_eff, state.dn, point.slopes, strict=True)
    stiffness = np.array([law.stiffness(R, dn, c) for R, dn, c in per_contact], dtype=float)
    g.attrs["pad_names"] = list(model.topology.pad_names)
    for key, value in law.describe().items():
        g.attrs["law" if key == "law" else f"law_{key}"] = value
    g.attrs["frame"] = "point, normal, sample_point, sample_normal: object body frame; rest: world"
    L.put(g, "point", (state.object_points - d) @ rot, "m")  # row-wise Rᵀ(x − d)
    L.put(g, "normal", (-state.normals) @ rot, "1")  # outward: minus the pad → object normal
    L.put(g, "sample_point", point.geometry.points, "m")
    L.put(g, "sample_normal", point.geometry.normals, "1")
    L.put(g, "curvature", kappa, "1/m")
    L.put(g, "radius_of_curvature", rho, "m")
    L.put(g, "pad_radius", radii, "m")
    L.put(g, "effective_radius", r_eff, "m")
    L.put(g, "pad_centre", rec.pad_centres, "m")
    L.put(g, "dn", state.dn, "m")
    L.put(g, "dt", state.dt, "m")
    L.put(g, "c", point.slopes, "1")
    L.put(g, "f_n", state.f_n, "N")
    L.put(g, "f_t", state.f_t, "N")
    L.put(g, "force", state.forces, "N")
    L.put(g, "contact_normal", state.normals, "1")
    L.put(g, "tangent", state.tangents, "1")
    L.put(g, "stiffness", stiffness, "N/m", rows="f_t, f_n", columns="dt, dn")


def _fill_simulation(g: h5py.Group, sim, names, q_units, pad_names) -> None:
    g.attrs["message"] = str(sim.message)
    L.put(g, "verdict", str(sim.verdict), "")
    L.put(g, "rate", float(sim.rate), "1/s")
    L.put(g, "predicted_rate", float(sim.predicted_rate), "1/s")
    L.put(g, "success", bool(sim.success), "1")
    L.put(g, "wall_time", float(sim.wall_time), "s")
    L.put(g, "perturbation", sim.perturbation, L.join_units(q_units), components=names)
    L.put(g, "t", sim.t, "s")
    L.put(g, "q", sim.q, L.join_units(q_units), components=names)
    L.put(g, "qd", sim.qd, L.join_units([f"{u}/s" for u in q_units]), components=names)
    L.put(g, "dn", sim.dn, "m", components=pad_names)
    L.put(g, "slipping", np.asarray(sim.slipping, dtype=bool), "1", components=pad_names)


def check_bundle(bundle, owner: str = "write_map") -> None:
    """Every array of a map's :class:`~codesign.maps.ArrayBundle` lies on its 1-D axes."""
    axes = [a.name for a in bundle.arrays if len(a.dims) == 1 and a.dims[0] == a.name]
    for a in bundle.arrays:
        if any(dim not in axes for dim in a.dims):
            raise ResultsError(f"{owner}: {a.name!r} has axes {a.dims}, the scales are {axes}")
    named = list(bundle.attrs.get("axes", ()))
    if sorted(named) != sorted(axes):
        raise ResultsError(f"{owner}: the bundle's 'axes' attribute {named} must name {axes}")


def _units(u: str) -> str:
    return "1" if u == "-" else u  # codesign.maps writes "-" for dimensionless


def fill_bundle(g: h5py.Group, bundle, **attrs: Any) -> None:
    """Write an :class:`~codesign.maps.ArrayBundle` into the empty group ``g``.

    The bundle's attributes (then ``attrs``) become group attributes; its 1-D
    arrays named after themselves become HDF5 dimension scales, and every other
    array has them attached (xarray's h5netcdf engine, h5web and HDFView show
    named axes).
    """
    for key, value in {**bundle.attrs, **attrs}.items():
        g.attrs[key] = list(value) if isinstance(value, tuple | list) else value
    scales = {}
    for a in bundle.arrays:
        if len(a.dims) == 1 and a.dims[0] == a.name:
            ds = L.put(g, a.name, np.asarray(a.data), _units(a.units))
            ds.make_scale(a.name)
            scales[a.name] = ds
    for a in bundle.arrays:
        if a.name not in scales:
            ds = L.put(g, a.name, np.asarray(a.data), _units(a.units))
            for i, dim in enumerate(a.dims):
                ds.dims[i].attach_scale(scales[dim])
