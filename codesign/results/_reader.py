"""The results reader: typed, frozen views of a results file.

Private module of :mod:`codesign.results` (see there and ``results/README.md``
for the layout).

Import convention::

    import codesign as cds

    with cds.results.open("results/study.h5") as res:
        best = res.designs["best"]
"""

from __future__ import annotations

import math
import re
import types
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from codesign.errors import ResultsError
from codesign.results import _layout as L
from codesign.results import _storage as S
from codesign.results._units import replay

__all__ = [
    "CombinationsView",
    "ContactsView",
    "DesignView",
    "FeasibilityTable",
    "FeasibilityView",
    "IncompleteResultsWarning",
    "MapView",
    "ObjectView",
    "ResultsFile",
    "SimulationView",
    "map_dataset",
    "open",
]


class IncompleteResultsWarning(UserWarning):
    """A results file whose ``status`` is not ``"complete"`` was opened."""


def _fields(group: h5py.Group, names) -> dict[str, Any]:
    return {n: L.read(group[n]) for n in names}


def _attrs(obj: h5py.HLObject) -> Mapping[str, Any]:
    """A group's attributes without the HDF5 dimension-scale and NeXus bookkeeping."""
    skip = {"DIMENSION_LIST", "REFERENCE_LIST", "CLASS", "NAME", *L.NEXUS_KEYS}
    axes = L.read_attr(obj, "axes", ()) if "NX_class" in obj.attrs else ()
    skip.update(f"{a}_indices" for a in (axes if isinstance(axes, tuple) else (axes,)))
    return types.MappingProxyType({k: L.read_attr(obj, k) for k in obj.attrs if k not in skip})


@dataclass(frozen=True, eq=False)
class ObjectView:
    """``/object/<name>``: boundary samples (body frame) and mass properties.

    ``s`` [-], ``points`` [m], ``normals`` [-], ``curvature`` [1/m], ``rho`` [m]
    (inf: flat), ``centres`` [m], ``kind`` (str), ``mass`` [kg], ``inertia``
    [kg·m²], ``pose`` [m, m, rad], ``centroid`` [m], ``wrench`` [N, N, N·m],
    ``gravity`` [m/s²].
    """

    name: str
    index: int
    description: str
    s: np.ndarray
    points: np.ndarray
    normals: np.ndarray
    curvature: np.ndarray
    rho: np.ndarray
    centres: np.ndarray
    kind: np.ndarray
    mass: float
    inertia: float
    pose: np.ndarray
    centroid: np.ndarray
    wrench: np.ndarray
    gravity: np.ndarray


@dataclass(frozen=True, eq=False)
class CombinationsView:
    """``/combinations/<name>``: combinations and their force stage (body frame).

    ``indices`` (m, k); ``preselected``, ``force_feasible`` (m,) bool;
    ``preselect_reason``, ``force_status``, ``force_reason`` (m,) str;
    ``objective`` (m,) [N²]; ``f_n``, ``f_t`` (m, k) [N]; ``forces`` (m, k, 2) [N];
    ``dn`` (m, k) [m]; ``c`` (m, k) [-]; ``pad_centres`` (m, k, 2) [m];
    ``approach`` (m, k, 2) unit vectors.
    """

    scenario: str
    mu_eff: float
    indices: np.ndarray
    preselected: np.ndarray
    preselect_reason: np.ndarray
    force_feasible: np.ndarray
    force_status: np.ndarray
    force_reason: np.ndarray
    objective: np.ndarray
    f_n: np.ndarray
    f_t: np.ndarray
    forces: np.ndarray
    dn: np.ndarray
    c: np.ndarray
    pad_centres: np.ndarray
    approach: np.ndarray


@dataclass(frozen=True, eq=False)
class FeasibilityTable:
    """``/feasibility/<name>``: one entry per work unit (combination, cell).

    ``done`` says which units are stored; the others hold NaN / False / "" / 0.
    Scalars (m, n_cells): ``feasible``, ``certified`` (bool), ``margin`` [-],
    ``decay_rate`` [1/s], ``status``, ``message`` (str), ``iterations``,
    ``attempts`` (int), ``solve_time`` [s], ``objective``, ``reach_residual`` [m].
    Points (m, n_cells, ·): ``dims``, ``q_g``, ``gains``, ``dn``, ``slopes``,
    ``f_n``, ``f_t``, ``tau_star``.
    """

    scenario: str
    done: np.ndarray
    feasible: np.ndarray
    certified: np.ndarray
    margin: np.ndarray
    decay_rate: np.ndarray
    status: np.ndarray
    message: np.ndarray
    iterations: np.ndarray
    attempts: np.ndarray
    solve_time: np.ndarray
    objective: np.ndarray
    reach_residual: np.ndarray
    dims: np.ndarray
    q_g: np.ndarray
    gains: np.ndarray
    dn: np.ndarray
    slopes: np.ndarray
    f_n: np.ndarray
    f_t: np.ndarray
    tau_star: np.ndarray

    @property
    def complete(self) -> bool:
        """Every work unit is stored."""
        return bool(np.all(self.done))


@dataclass(frozen=True, eq=False)
class FeasibilityView:
    """``/feasibility``: the dimension cells and one table per object.

    ``cell_lower``, ``cell_upper`` (n_cells, n_dims) [dimension units]; ``edges``
    the per-dimension interval edges; ``tables`` by object name (also ``view[name]``).
    """

    dimension_names: tuple[str, ...]
    dimension_units: tuple[str, ...]
    cells: np.ndarray
    cell_lower: np.ndarray
    cell_upper: np.ndarray
    edges: Mapping[str, np.ndarray]
    tables: Mapping[str, FeasibilityTable]

    def __getitem__(self, scenario: str) -> FeasibilityTable:
        return self.tables[scenario]

    @property
    def n_cells(self) -> int:
        """Number of dimension cells."""
        return int(self.cell_lower.shape[0])


@dataclass(frozen=True, eq=False)
class ContactsView:
    """``/designs/<id>/contacts``: per contact (k rows), enough to rebuild the object's Kp.

    ``point`` [m] and outward ``normal`` in the object's body frame (the object end
    of the overlap and the outward normal there); ``sample_point``,
    ``sample_normal`` the boundary sample of the combination; ``curvature`` [1/m],
    ``radius_of_curvature`` [m] (inf: flat); ``pad_radius``, ``effective_radius``
    [m]; ``pad_centre`` [m] (world); ``dn``, ``dt`` [m]; ``c`` [-]; ``f_n``,
    ``f_t`` [N]; ``force`` [N], ``contact_normal`` (pad → object), ``tangent``
    (world); ``stiffness`` (k, 2, 2) [N/m], rows (f_t, f_n), columns (δt, δn);
    ``law`` the contact law's parameters (SI).
    """

    pad_names: tuple[str, ...]
    law: Mapping[str, Any]
    point: np.ndarray
    normal: np.ndarray
    sample_point: np.ndarray
    sample_normal: np.ndarray
    curvature: np.ndarray
    radius_of_curvature: np.ndarray
    pad_radius: np.ndarray
    effective_radius: np.ndarray
    pad_centre: np.ndarray
    dn: np.ndarray
    dt: np.ndarray
    c: np.ndarray
    f_n: np.ndarray
    f_t: np.ndarray
    force: np.ndarray
    contact_normal: np.ndarray
    tangent: np.ndarray
    stiffness: np.ndarray


@dataclass(frozen=True, eq=False)
class SimulationView:
    """``/designs/<id>/simulation``: the nonlinear check.

    ``verdict`` (str), fitted ``rate`` and linear ``predicted_rate`` [1/s],
    ``success``, ``message``, ``wall_time`` [s], ``perturbation`` (n,), and the
    trajectory ``t`` [s], ``q``, ``qd`` (samples, n), ``dn`` [m], ``slipping``
    (samples, k).
    """

    verdict: str
    rate: float
    predicted_rate: float
    success: bool
    message: str
    wall_time: float
    perturbation: np.ndarray
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    dn: np.ndarray
    slipping: np.ndarray


@dataclass(frozen=True, eq=False)
class DesignView:
    """``/designs/<id>``: one design, its linearisation and its checks.

    ``dims`` [dimension units] with ``dimension_names``; ``gains`` with
    ``gain_names``; configuration ``q`` with ``coordinate_names``; ``tau_star``;
    ``D``, ``Kp``, ``Kd`` (n, n) in SI (see ``results/README.md``);
    ``eigenvalues`` of A [1/s] (complex); ``alpha`` [1/s²], ``beta`` [1/s],
    ``gamma`` [1/s²], ``delta`` [1/s], ``margin`` [-], ``certified``,
    ``decay_rate`` [1/s]; ``contacts``; ``simulation`` (None if not run).

    Classical quality of the contacts (layout 1.1; ``None``/NaN in 1.0 files):
    ``force_closure``, the Ferrari–Canny ``epsilon`` [-] (the largest ball about
    the origin in the hull of the friction-cone edge wrenches with unit normal
    forces, torques divided by ``epsilon_torque_scale`` [m]; 0 without closure).
    """

    id: str
    success: bool
    status: str
    message: str
    scenario: str
    combination: int
    cell: int
    topology: str
    controller: str
    dimension_names: tuple[str, ...]
    dims: np.ndarray
    gain_names: tuple[str, ...]
    gains: np.ndarray
    coordinate_names: tuple[str, ...]
    q: np.ndarray
    tau_star: np.ndarray
    D: np.ndarray
    Kp: np.ndarray
    Kd: np.ndarray
    eigenvalues: np.ndarray
    equilibrium_residual: np.ndarray
    alpha: float
    beta: float
    gamma: float
    delta: float
    margin: float
    certified: bool
    decay_rate: float
    residual: float
    iterations: int
    solve_time: float
    objective: float
    contacts: ContactsView
    simulation: SimulationView | None
    force_closure: bool | None = None
    epsilon: float = math.nan
    epsilon_torque_scale: float = math.nan


@dataclass(frozen=True, eq=False)
class MapView:
    """``/maps/<name>``: a stability map on a grid of gains.

    ``axes`` (gain names), ``values`` (1-D axis values by axis), ``units`` (by
    axis and by value), and on the grid (axis 0 = ``axes[0]``): ``margin`` [-],
    ``certified`` (bool), ``decay_rate`` [1/s], ``alpha`` [1/s²], ``beta``
    [1/s], ``gamma`` [1/s²], ``delta`` [1/s]; ``attrs`` holds the rest (design
    gains, robustness distances).
    """

    name: str
    path: Path
    design: str
    axes: tuple[str, ...]
    values: Mapping[str, np.ndarray]
    units: Mapping[str, str]
    margin: np.ndarray
    certified: np.ndarray
    decay_rate: np.ndarray
    alpha: np.ndarray
    beta: np.ndarray
    gamma: np.ndarray
    delta: np.ndarray
    attrs: Mapping[str, Any]

    def to_xarray(self):
        """The map as an ``xarray.Dataset`` with the gains as named coordinates (loaded)."""
        return map_dataset(self.path, self.name)


def map_dataset(path, name: str):
    """Open ``/maps/<name>`` of a results file with xarray (engine h5netcdf), loaded in memory.

    The axes come out as dimension coordinates named after the gains, each value
    as a data variable on them, with their ``units`` attributes.

    Returns
    -------
    xarray.Dataset
    """
    import xarray as xr

    with xr.open_dataset(path, group=f"maps/{name}", engine="h5netcdf", phony_dims="access") as ds:
        return ds.load()


@dataclass(frozen=True, eq=False)
class PlanView:
    """``/plan/<object>``: Algorithm 6.2 for one object of a given gripper.

    ``indices`` (m, k) boundary samples of each combination, ``status`` and
    ``message`` per combination, ``force_bound`` and ``total_force`` [N²],
    ``best_s`` the best grasp's boundary fractions [-]; ``attrs``: ``success``,
    ``reason``, ``mode``, ``n_solves``, ``best`` (row, -1 if none), ``design``
    (the id the best grasp is stored as under ``/designs``).
    """

    name: str
    indices: np.ndarray
    status: np.ndarray
    message: np.ndarray
    force_bound: np.ndarray
    total_force: np.ndarray
    best_s: np.ndarray
    attrs: Mapping[str, Any]


@dataclass(frozen=True, eq=False)
class RefinementView:
    """``/refinement``: per scenario of the refined design, served or not.

    ``object`` (names), ``combination``, ``success``, ``message`` (why not),
    ``margin`` [-], ``decay_rate`` [1/s], ``design`` (the id it was stored as,
    ``""`` when not served); ``attrs``: ``method``, ``status``, ``message``,
    ``success``, ``cell``, ``worst_margin``, ``iterations``.
    """

    object: np.ndarray
    combination: np.ndarray
    success: np.ndarray
    message: np.ndarray
    margin: np.ndarray
    decay_rate: np.ndarray
    design: np.ndarray
    attrs: Mapping[str, Any]


@dataclass(frozen=True, eq=False)
class RegionView:
    """``/regions/<name>``: a grasp-region map over the two contact positions (seed 004).

    ``s1``, ``s2`` are the boundary fractions of pad 1 and pad 2 [-] (the axes);
    on the grid (axis 0 = ``s1``): ``feasible`` (bool), ``margin`` [-],
    ``decay_rate`` [1/s], ``status``; ``attrs`` holds the rest (object, arcs,
    region sizes).
    """

    name: str
    s1: np.ndarray
    s2: np.ndarray
    feasible: np.ndarray
    margin: np.ndarray
    decay_rate: np.ndarray
    status: np.ndarray
    attrs: Mapping[str, Any]


_MAP_FIELDS = ("margin", "certified", "decay_rate", "alpha", "beta", "gamma", "delta")


# ---- opening checks ----------------------------------------------------------------------
#
# A results file may come from someone else. Before any view reads it, open() walks it once
# and refuses what this layout never writes and what would make HDF5 read outside the file:
# external links, external storage, virtual datasets, filters other than HDF5's own, and
# datasets of the wrong kind or shape where a view reads them.

_SAFE_FILTERS = {1: "deflate", 2: "shuffle", 3: "fletcher32", 4: "szip", 5: "nbit",
                 6: "scaleoffset", 32000: "lzf"}  # fmt: skip
_ROOT_TEXT = ("format_version", "status", "study_toml", "study_name", "codesign_version",
              "created")  # fmt: skip
_GROUPS = ("object", "combinations", "feasibility", "designs", "maps", "timings")

_F, _I, _B, _S, _C = "float", "int", "bool", "str", "complex"
_OBJECT = {"s": _F, "points": _F, "normals": _F, "curvature": _F, "rho": _F, "centres": _F,
           "kind": _S, "mass": _F, "inertia": _F, "pose": _F, "centroid": _F, "wrench": _F,
           "gravity": _F}  # fmt: skip
_COMBINATIONS = {"indices": _I, "preselected": _B, "preselect_reason": _S,
                 "force_feasible": _B, "force_status": _S, "force_reason": _S,
                 "objective": _F, "f_n": _F, "f_t": _F, "forces": _F, "dn": _F, "c": _F,
                 "pad_centres": _F, "approach": _F}  # fmt: skip
_TABLE = {"done": _B, "feasible": _B, "certified": _B, "margin": _F, "decay_rate": _F,
          "status": _S, "message": _S, "iterations": _I, "attempts": _I, "solve_time": _F,
          "objective": _F, "reach_residual": _F, "dims": _F, "q_g": _F, "gains": _F, "dn": _F,
          "slopes": _F, "f_n": _F, "f_t": _F, "tau_star": _F}  # fmt: skip
_DESIGN = {"dimension_names": _S, "gain_names": _S, "coordinate_names": _S, "dims": _F,
           "gains": _F, "q": _F, "tau_star": _F, "D": _F, "Kp": _F, "Kd": _F,
           "eigenvalues": _C, "equilibrium_residual": _F, "alpha": _F, "beta": _F,
           "gamma": _F, "delta": _F, "margin": _F, "certified": _B, "decay_rate": _F,
           "residual": _F, "iterations": _I, "solve_time": _F, "objective": _F}  # fmt: skip
_DESIGN_OPTIONAL = {"force_closure": _B, "epsilon": _F, "epsilon_torque_scale": _F}
_DESIGN_ATTRS = ("success", "status", "message", "scenario", "combination", "cell", "topology",
                 "controller")  # fmt: skip
_CONTACTS = {name: _F for name in ("point", "normal", "sample_point", "sample_normal",
                                   "curvature", "radius_of_curvature", "pad_radius",
                                   "effective_radius", "pad_centre", "dn", "dt", "c", "f_n",
                                   "f_t", "force", "contact_normal", "tangent",
                                   "stiffness")}  # fmt: skip
_SIMULATION = {"verdict": _S, "rate": _F, "predicted_rate": _F, "success": _B,
               "wall_time": _F, "perturbation": _F, "t": _F, "q": _F, "qd": _F, "dn": _F,
               "slipping": _B}  # fmt: skip
_MAP = {"margin": _F, "certified": _B, "decay_rate": _F, "alpha": _F, "beta": _F,
        "gamma": _F, "delta": _F}  # fmt: skip
_REGION = {"s1": _F, "s2": _F, "feasible": _B, "margin": _F, "decay_rate": _F, "status": _S}
_PLAN = {"indices": _I, "status": _S, "message": _S, "force_bound": _F, "total_force": _F,
         "best_s": _F}  # fmt: skip
_REFINEMENT = {"object": _S, "combination": _I, "success": _B, "message": _S, "margin": _F,
               "decay_rate": _F, "design": _S}  # fmt: skip
_SCALARS = {"mass", "inertia", "alpha", "beta", "gamma", "delta", "margin", "certified",
            "decay_rate", "residual", "iterations", "solve_time", "objective", "force_closure",
            "epsilon", "epsilon_torque_scale", "verdict", "rate", "predicted_rate", "success",
            "wall_time"}  # fmt: skip
"""Members stored as scalars in an object, a design or a simulation (arrays elsewhere)."""


def _bad(path: Path, what: str) -> ResultsError:
    return ResultsError(f"codesign.results.open: {path}: {what}; refusing to read it")


def _kind_of(ds: h5py.Dataset) -> str:
    dt = ds.dtype
    if h5py.check_string_dtype(dt) is not None:
        return _S
    if dt.kind == "b":
        return _B
    if dt.kind in "iu":
        return _I
    if dt.kind == "f":
        return _F
    if dt.kind == "c":
        return _C
    return f"dtype {dt}"


_ACCEPTS = {_F: (_F, _I), _I: (_I,), _B: (_B, _I), _S: (_S,), _C: (_C, _F, _I)}


def _check_members(path: Path, g: h5py.Group, expected: Mapping[str, str], optional=(),
                   scalars: bool = False) -> None:  # fmt: skip
    """Each expected member of ``g`` exists (unless optional) as a dataset of the right kind.

    With ``scalars``, the members named in :data:`_SCALARS` must be scalars, the others
    arrays; otherwise every member (but a string) must be an array.
    """
    for name, kind in expected.items():
        if name not in g:
            if name in optional:
                continue
            raise _bad(path, f"{g.name}/{name} is missing")
        ds = g[name]
        if not isinstance(ds, h5py.Dataset):
            raise _bad(path, f"{g.name}/{name} is a group, not a dataset")
        found = _kind_of(ds)
        if found not in _ACCEPTS[kind]:
            raise _bad(path, f"{g.name}/{name} holds {found} data, the layout stores {kind} there")
        scalar = scalars and name in _SCALARS
        if scalar and ds.shape != ():
            raise _bad(path, f"{g.name}/{name} has shape {ds.shape}, the layout stores a scalar")
        if not scalar and ds.shape == () and kind != _S:
            raise _bad(path, f"{g.name}/{name} is a scalar, the layout stores an array")


def _groups(path: Path, parent: h5py.Group):
    for name, g in parent.items():
        if not isinstance(g, h5py.Group):
            raise _bad(path, f"{g.name} is a dataset, the layout stores a group there")
        yield name, g


def _require_attrs(path: Path, obj: h5py.HLObject, names) -> None:
    for key in names:
        if key not in obj.attrs:
            raise _bad(path, f"{obj.name} lacks its attribute {key!r}")


def _shape(path: Path, g: h5py.Group, name: str, shape: tuple[int, ...]) -> None:
    if g[name].shape != shape:
        raise _bad(path, f"{g.name}/{name} has shape {g[name].shape}, expected {shape}")


def _check_storage(path: Path, f: h5py.File) -> None:
    """No external links, external storage, virtual datasets or unknown filters anywhere."""

    def visit(name: str, obj: Any) -> None:
        if isinstance(obj, h5py.Group):
            for key in obj:
                link = obj.get(key, getlink=True)
                if isinstance(link, h5py.ExternalLink):
                    raise _bad(path, f"{obj.name.rstrip('/')}/{key} is an external link to "
                               f"{link.filename!r}; results files hold their own data")  # fmt: skip
            return
        if obj.is_virtual:
            raise _bad(path, f"{obj.name} is a virtual dataset (its data live in other files)")
        if obj.external:
            raise _bad(path, f"{obj.name} uses external storage (its bytes are read from "
                       f"{obj.external[0][0]!r}); results files hold their own data")  # fmt: skip
        dcpl = obj.id.get_create_plist()
        for i in range(dcpl.get_nfilters()):
            code = dcpl.get_filter(i)[0]
            if code not in _SAFE_FILTERS:
                raise _bad(path, f"{obj.name} uses HDF5 filter {code}, not one of HDF5's own "
                           "(a filter plugin would be loaded to read it)")  # fmt: skip
        kind = _kind_of(obj)
        if kind.startswith("dtype"):  # compound, reference, opaque, enum, vlen: not ours
            raise _bad(path, f"{obj.name} holds data of {kind}, which this layout never writes")

    visit("/", f)
    f.visititems(visit)


def _check_file(f: h5py.File, path: Path) -> None:
    """The opening checks: a codesign file of a readable layout, with its own data only."""
    version = L.read_attr(f, "format_version")
    if version is None:
        raise ResultsError(
            f"codesign.results.open: {path} is not a codesign results file (an HDF5 file "
            "without the root attribute format_version)"
        )
    if not isinstance(version, str) or not re.fullmatch(r"\d+\.\d+", version):
        raise ResultsError(
            f"codesign.results.open: {path} has format_version {version!r}, not a "
            f"major.minor version; this codesign reads {L.FORMAT_VERSION}"
        )
    if version.split(".")[0] != L.FORMAT_VERSION.split(".")[0]:
        raise ResultsError(
            f"codesign.results.open: {path} has format_version {version}, this codesign "
            f"reads {L.FORMAT_VERSION.split('.')[0]}.x"
        )
    for key in _ROOT_TEXT:
        value = L.read_attr(f, key)
        if not isinstance(value, str):
            shown = "is missing" if value is None else f"is {type(value).__name__}, not text"
            raise _bad(path, f"the root attribute {key} {shown}")
    _check_storage(path, f)
    for name in _GROUPS:
        if name not in f or not isinstance(f[name], h5py.Group):
            raise _bad(path, f"the group /{name} is missing")
    for _, g in _groups(path, f["object"]):
        _require_attrs(path, g, ("index",))
        _check_members(path, g, _OBJECT, scalars=True)
    for _, g in _groups(path, f["combinations"]):
        _require_attrs(path, g, ("mu_eff",))
        _check_members(path, g, _COMBINATIONS)
    feas = f["feasibility"]
    if "cell_lower" in feas:
        _check_members(path, feas, {"dimension_names": _S, "dimension_units": _S, "cells": _I,
                                    "cell_lower": _F, "cell_upper": _F})  # fmt: skip
        names = L.read(feas["dimension_names"])
        if "edges" not in feas or not isinstance(feas["edges"], h5py.Group):
            raise _bad(path, "/feasibility/edges is missing")
        _check_members(path, feas["edges"], {str(n): _F for n in np.atleast_1d(names)})
        for key, g in feas.items():
            if isinstance(g, h5py.Group) and key != "edges":
                _check_members(path, g, _TABLE)
    for _, g in _groups(path, f["designs"]):
        _check_design(path, g)
    for _, g in _groups(path, f["maps"]):
        _require_attrs(path, g, ("axes",))
        axes = L.read_attr(g, "axes")
        axes = axes if isinstance(axes, tuple) else (axes,)
        if not all(isinstance(a, str) for a in axes):
            raise _bad(path, f"{g.name} has axes {axes!r}, not gain names")
        _check_members(path, g, {**{a: _F for a in axes}, **_MAP})
        grid = tuple(g[a].shape[0] if g[a].ndim == 1 else -1 for a in axes)
        for name in _MAP:
            _shape(path, g, name, grid)
    for key, expected in (("regions", _REGION), ("plan", _PLAN)):
        for _, g in _groups(path, f[key]) if key in f else ():
            _check_members(path, g, expected)
    if "refinement" in f:
        _check_members(path, f["refinement"], _REFINEMENT)
    for key, ds in f["timings"].items():
        if not isinstance(ds, h5py.Dataset) or _kind_of(ds) not in (_F, _I) or ds.shape != ():
            raise _bad(path, f"/timings/{key} is not a number (the layout stores a scalar time)")
    if "log" in f:
        _check_members(path, f["log"], {"text": _S})


def _check_design(path: Path, g: h5py.Group) -> None:
    _require_attrs(path, g, _DESIGN_ATTRS)
    _check_members(path, g, {**_DESIGN, **_DESIGN_OPTIONAL}, optional=_DESIGN_OPTIONAL,
                   scalars=True)  # fmt: skip
    n_d, n_k, n = (g[k].shape[0] if g[k].ndim == 1 else -1
                   for k in ("dimension_names", "gain_names", "coordinate_names"))  # fmt: skip
    for name, shape in (("dims", (n_d,)), ("gains", (n_k,)), ("q", (n,)), ("D", (n, n)),
                        ("Kp", (n, n)), ("Kd", (n, n)), ("eigenvalues", (2 * n,)),
                        ("equilibrium_residual", (n,))):  # fmt: skip
        _shape(path, g, name, shape)
    if "contacts" not in g or not isinstance(g["contacts"], h5py.Group):
        raise _bad(path, f"{g.name}/contacts is missing")
    c = g["contacts"]
    _require_attrs(path, c, ("pad_names",))
    _check_members(path, c, _CONTACTS)
    k = len(np.atleast_1d(c.attrs["pad_names"]))
    for name in _CONTACTS:
        if c[name].ndim == 0 or c[name].shape[0] != k:
            raise _bad(path, f"{c.name}/{name} has shape {c[name].shape}, not one row per "
                       f"contact ({k})")  # fmt: skip
    if "simulation" in g:
        _check_members(path, g["simulation"], _SIMULATION, scalars=True)


class ResultsFile:
    """A results file opened for reading; use :func:`open`.

    Every property returns frozen views holding numpy arrays (read-only copies),
    read on first access. A file whose status is not ``"complete"`` opens with an
    :class:`IncompleteResultsWarning`; :attr:`complete` tells it too.
    """

    def __init__(self, path, *, warn: bool = True):
        self.path = Path(path)
        if not self.path.exists():
            raise FileNotFoundError(f"codesign.results.open: no file {self.path}")
        if not self.path.is_file():
            raise ResultsError(f"codesign.results.open: {self.path} is not a file")
        try:
            self._f = h5py.File(self.path, "r")
        except OSError as exc:
            raise ResultsError(
                f"codesign.results.open: {self.path} is not an HDF5 file or is damaged "
                f"({' '.join(str(exc).split())})"
            ) from None
        try:
            _check_file(self._f, self.path)  # the file as it is on disk, before any journal
            self._fold_journal()
        except BaseException:
            self._f.close()
            raise
        if warn and not self.complete:
            warnings.warn(
                f"{self.path}: status is {self.status!r}, not 'complete' — the run was "
                "interrupted or failed; its results are partial",
                IncompleteResultsWarning,
                stacklevel=3,
            )

    def _fold_journal(self) -> None:
        """An unfinished run's file is read with its journal folded in (in memory).

        The units a run stored since its file was last committed are in the
        journal ``<file>.journal`` (see :class:`codesign.results.ResultsWriter`);
        the view shows them as :meth:`ResultsWriter.resume` will. The file itself
        is not changed.
        """
        run_id = L.read_attr(self._f, "run_id")
        if not run_id or L.read_attr(self._f, "status") == L.STATUS_COMPLETE:
            return
        records = S.read_journal(self.path, str(run_id))
        after = int(L.read_attr(self._f, "journal_seq", 0))
        if not any(int(r["seq"]) > after for r in records):
            return
        self._f.close()
        self._f = S.memory_file(self.path.read_bytes())
        if L.read_attr(self._f, "run_id") == run_id:  # still the same run's file
            replay(self._f, records, int(L.read_attr(self._f, "journal_seq", 0)))

    # ---- root attributes ------------------------------------------------------

    def _root(self, key: str) -> Any:
        return L.read_attr(self._f, key)

    @property
    def status(self) -> str:
        """``"running"``, ``"interrupted"``, ``"complete"`` or ``"failed: <reason>"``."""
        return self._root("status")

    @property
    def complete(self) -> bool:
        """The run finished (``status == "complete"``)."""
        return self.status == L.STATUS_COMPLETE

    @property
    def study_toml(self) -> str:
        """The verbatim study TOML."""
        return self._root("study_toml")

    @property
    def study_name(self) -> str:
        """The study's name."""
        return self._root("study_name")

    @property
    def version(self) -> str:
        """The codesign version that wrote the file."""
        return self._root("codesign_version")

    @property
    def git_hash(self) -> str:
        """The git commit of the codesign checkout that wrote the file (or ``"unknown"``)."""
        return self._root("git_hash")

    @property
    def format_version(self) -> str:
        """The layout version."""
        return self._root("format_version")

    @property
    def created(self) -> str:
        """Creation time, ISO 8601 UTC."""
        return self._root("created")

    # ---- groups -------------------------------------------------------------------

    @cached_property
    def objects(self) -> Mapping[str, ObjectView]:
        """``/object``: the objects (scenarios) by name."""
        out = {}
        for name, g in self._f["object"].items():
            out[name] = ObjectView(
                name=name, index=int(g.attrs["index"]),
                description=L.read_attr(g, "description", ""),
                **_fields(g, ("s", "points", "normals", "curvature", "rho", "centres", "kind",
                              "mass", "inertia", "pose", "centroid", "wrench", "gravity")),
            )  # fmt: skip
        return types.MappingProxyType(dict(sorted(out.items(), key=lambda kv: kv[1].index)))

    @cached_property
    def combinations(self) -> Mapping[str, CombinationsView]:
        """``/combinations``: combinations and force stage by object name."""
        names = ("indices", "preselected", "preselect_reason", "force_feasible", "force_status",
                 "force_reason", "objective", "f_n", "f_t", "forces", "dn", "c", "pad_centres",
                 "approach")  # fmt: skip
        return types.MappingProxyType({
            name: CombinationsView(scenario=name, mu_eff=float(L.read_attr(g, "mu_eff")),
                                   **_fields(g, names))
            for name, g in self._f["combinations"].items()
        })  # fmt: skip

    @cached_property
    def feasibility(self) -> FeasibilityView | None:
        """``/feasibility``, or None if no feasibility stage was started."""
        g = self._f["feasibility"]
        if "cell_lower" not in g:
            return None
        names = tuple(L.read(g["dimension_names"]))
        table_fields = [f for f in FeasibilityTable.__dataclass_fields__ if f != "scenario"]
        tables = {
            key: FeasibilityTable(scenario=key, **_fields(g[key], table_fields))
            for key in g
            if isinstance(g[key], h5py.Group) and key != "edges"
        }
        return FeasibilityView(
            dimension_names=names,
            dimension_units=tuple(L.read(g["dimension_units"])),
            cells=L.read(g["cells"]),
            cell_lower=L.read(g["cell_lower"]),
            cell_upper=L.read(g["cell_upper"]),
            edges=types.MappingProxyType({n: L.read(g["edges"][n]) for n in names}),
            tables=types.MappingProxyType(tables),
        )

    @cached_property
    def designs(self) -> Mapping[str, DesignView]:
        """``/designs``: the designs by id."""
        return types.MappingProxyType(
            {k: self._design(k, g) for k, g in self._f["designs"].items()}
        )

    @staticmethod
    def _design(key: str, g: h5py.Group) -> DesignView:
        c = g["contacts"]
        law_keys = [k for k in c.attrs if k == "law" or k.startswith("law_")]
        contacts = ContactsView(
            pad_names=tuple(L.read_attr(c, "pad_names")),
            law=types.MappingProxyType(
                {("law" if k == "law" else k[4:]): L.read_attr(c, k) for k in law_keys}
            ),
            **_fields(c, [f for f in ContactsView.__dataclass_fields__
                          if f not in ("pad_names", "law")]),
        )  # fmt: skip
        sim = None
        if "simulation" in g:
            s = g["simulation"]
            sim = SimulationView(
                message=L.read_attr(s, "message", ""),
                **_fields(s, [f for f in SimulationView.__dataclass_fields__ if f != "message"]),
            )
        keys = ("success", "status", "message", "scenario", "combination", "cell", "topology",
                "controller")  # fmt: skip
        attrs = {k: L.read_attr(g, k) for k in keys}
        names = ("dims", "gains", "q", "tau_star", "D", "Kp", "Kd", "eigenvalues",
                 "equilibrium_residual", "alpha", "beta", "gamma", "delta", "margin", "certified",
                 "decay_rate", "residual", "iterations", "solve_time", "objective")  # fmt: skip
        quality = {k: L.read(g[k]) for k in ("force_closure", "epsilon", "epsilon_torque_scale")
                   if k in g}  # fmt: skip
        if "force_closure" in quality:
            quality["force_closure"] = bool(quality["force_closure"])
        return DesignView(
            id=key,
            **quality,
            dimension_names=tuple(L.read(g["dimension_names"])),
            gain_names=tuple(L.read(g["gain_names"])),
            coordinate_names=tuple(L.read(g["coordinate_names"])),
            contacts=contacts,
            simulation=sim,
            **{k: (bool(v) if k == "success" else v) for k, v in attrs.items()},
            **_fields(g, names),
        )

    @cached_property
    def maps(self) -> Mapping[str, MapView]:
        """``/maps``: the stability maps by name."""
        out = {}
        for name, g in self._f["maps"].items():
            axes = tuple(L.read_attr(g, "axes"))
            out[name] = MapView(
                name=name,
                path=self.path,
                design=L.read_attr(g, "design", ""),
                axes=axes,
                values=types.MappingProxyType({a: L.read(g[a]) for a in axes}),
                units=types.MappingProxyType({k: L.read_attr(g[k], "units") for k in g}),
                attrs=types.MappingProxyType(
                    {k: v for k, v in _attrs(g).items() if k not in ("axes", "design")}
                ),
                **_fields(g, _MAP_FIELDS),
            )
        return types.MappingProxyType(out)

    @cached_property
    def regions(self) -> Mapping[str, RegionView]:
        """``/regions``: the grasp-region maps by name (empty if the file has none)."""
        out = {}
        for name, g in self._f["regions"].items() if "regions" in self._f else ():
            out[name] = RegionView(
                name=name,
                s1=L.read(g["s1"]),
                s2=L.read(g["s2"]),
                feasible=np.asarray(L.read(g["feasible"]), dtype=bool),
                margin=L.read(g["margin"]),
                decay_rate=L.read(g["decay_rate"]),
                status=L.read(g["status"]),
                attrs=types.MappingProxyType(dict(_attrs(g))),
            )
        return types.MappingProxyType(out)

    @cached_property
    def plans(self) -> Mapping[str, PlanView]:
        """``/plan``: Algorithm 6.2's outcome per object (empty for a design study)."""
        out = {}
        for name, g in self._f["plan"].items() if "plan" in self._f else ():
            out[name] = PlanView(
                name=name, attrs=types.MappingProxyType(dict(_attrs(g))),
                **{k: L.read(g[k]) for k in ("indices", "status", "message", "force_bound",
                                              "total_force", "best_s")},
            )  # fmt: skip
        return types.MappingProxyType(out)

    @cached_property
    def log(self) -> tuple[str, ...]:
        """``/log/text``: what the solvers printed during the run, one line per entry."""
        if "log" not in self._f:
            return ()
        return tuple(str(x) for x in L.read(self._f["log"]["text"]))

    @cached_property
    def refinement(self) -> RefinementView | None:
        """``/refinement``: the refinement's outcome per object (None if not written)."""
        if "refinement" not in self._f:
            return None
        g = self._f["refinement"]
        return RefinementView(
            attrs=types.MappingProxyType(dict(_attrs(g))),
            **{k: L.read(g[k]) for k in ("object", "combination", "success", "message",
                                          "margin", "decay_rate", "design")},
        )  # fmt: skip

    @cached_property
    def timings(self) -> Mapping[str, float]:
        """``/timings``: named wall times [s]."""
        return types.MappingProxyType({k: float(L.read(d)) for k, d in self._f["timings"].items()})

    def units(self, name: str) -> str | tuple:
        """The units of the entries of dataset ``name`` (e.g. ``"designs/best/q"``).

        One str when every entry shares its unit, otherwise a tuple along the
        last axis (nested tuples (rows, columns) for ``D``, ``Kp``, ``Kd``). Reads
        the 1.1 string-array ``units`` attributes and the 1.0 comma-separated and
        ``SI: row_units/column_units`` forms alike.
        """
        if name not in self._f or not isinstance(self._f[name], h5py.Dataset):
            raise ResultsError(f"{self.path}: no dataset {name!r}")
        return L.entry_units(self._f[name])

    def map_dataset(self, name: str):
        """``/maps/<name>`` as an ``xarray.Dataset`` with named axes (see :func:`map_dataset`)."""
        if name not in self._f["maps"]:
            raise ResultsError(f"{self.path}: no map {name!r}; have {sorted(self._f['maps'])}")
        return map_dataset(self.path, name)

    # ---- context manager ------------------------------------------------------------

    def close(self) -> None:
        """Close the file (views already read stay valid)."""
        if self._f.id.valid:
            self._f.close()

    def __enter__(self) -> ResultsFile:
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        self.close()
        return False

    def __repr__(self) -> str:
        return f"ResultsFile({str(self.path)!r}, status={self.status!r})"


def open(path, *, warn: bool = True) -> ResultsFile:
    """Open a results file for reading (a context manager).

    Parameters
    ----------
    path : str or Path
    warn : bool
        Warn (:class:`IncompleteResultsWarning`) when the run is not complete.

    Returns
    -------
    ResultsFile

    Raises
    ------
    FileNotFoundError
        No such file.
    codesign.errors.ResultsError
        Not an HDF5 file, not a codesign results file, another major format version,
        a file that reads data from elsewhere (external links, external storage,
        virtual datasets, filter plugins), or a group or dataset a view reads that is
        missing or of the wrong kind or shape (e.g. ``Kp`` stored as text). The
        message names it.
    """
    return ResultsFile(path, warn=warn)
