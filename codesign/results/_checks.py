"""The results reader's opening checks: a results file is walked once before any view reads it.

Private module of :mod:`codesign.results` (used by :func:`codesign.results.open`;
see there and ``results/README.md`` for the layout).

Import convention::

    from codesign.results._checks import _check_file

    _check_file(h5py_file, path)  # raises codesign.errors.ResultsError, naming what is wrong
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from codesign.errors import ResultsError
from codesign.results import _layout as L
from codesign.results._units import SCALARS, VECTORS
from codesign.stability import StabilityRecord

# ---- opening checks ----------------------------------------------------------------------
#
# A results file may come from someone else. Before any view reads it, open() walks it once
# and refuses what this layout never writes and what would make HDF5 read outside the file:
# external links, external storage, virtual datasets, filters other than HDF5's own, and
# datasets of the wrong kind or shape where a view reads them.

_SAFE_FILTERS = {1: "deflate", 2: "shuffle", 3: "fletcher32", 32000: "lzf"}
"""The filters a results file may use: HDF5's lossless ones whose expansion on reading is
bounded (deflate inflates at most 1032:1); never a plugin, nbit, scaleoffset or szip."""

MAX_DATASET_BYTES = 64 * 2**20
"""Largest dataset a reader reads [bytes] (declared shape × item size): 64 MiB, eight times
the largest column of a feasibility table of :data:`codesign.study.MAX_SOLVES` units."""
MAX_DECLARED_BYTES = 64 * 2**20
"""Declared bytes a file may hold beyond :data:`MAX_EXPANSION` times its own size [bytes]."""
MAX_EXPANSION = 32
"""Largest ratio of a file's declared data (the sum over its datasets) to its size on disk,
beyond :data:`MAX_DECLARED_BYTES`: a small file cannot declare gigabytes of (unwritten or
highly compressed) data. Written results files stay below 1 (tested on every shipped study)."""
MAX_TRACE_SAMPLES = 1_000_000
"""Most time samples of a stored simulation trace."""
MAX_TABLE_WIDTH = 256
"""Most columns of one feasibility-table field (dimensions, gains, coordinates, contacts)."""
_ROOT_TEXT = ("format_version", "status", "study_toml", "study_name", "codesign_version",
              "created")  # fmt: skip
_ROOT_OPTIONAL_TEXT = ("topology_path", "topology_source")
_GROUPS = ("object", "combinations", "feasibility", "designs", "maps", "timings")

_F, _I, _B, _S, _C = "float", "int", "bool", "str", "complex"
_OBJECT = {"s": _F, "points": _F, "normals": _F, "curvature": _F, "rho": _F, "centres": _F,
           "kind": _S, "mass": _F, "inertia": _F, "pose": _F, "centroid": _F, "wrench": _F,
           "gravity": _F}  # fmt: skip
_COMBINATIONS = {"indices": _I, "preselected": _B, "preselect_reason": _S,
                 "force_feasible": _B, "force_status": _S, "force_reason": _S,
                 "objective": _F, "f_n": _F, "f_t": _F, "forces": _F, "dn": _F, "c": _F,
                 "pad_centres": _F, "approach": _F}  # fmt: skip
_TABLE = {"done": _B, **{ds: kind for ds, _, kind, _ in SCALARS}, **dict.fromkeys(VECTORS, _F)}
_STABILITY = {f.name: f.metadata["kind"] for f in StabilityRecord.fields()}  # float or bool
_DESIGN = {"dimension_names": _S, "gain_names": _S, "coordinate_names": _S, "dims": _F,
           "gains": _F, "q": _F, "tau_star": _F, "D": _F, "Kp": _F, "Kd": _F,
           "eigenvalues": _C, "equilibrium_residual": _F, **_STABILITY, "residual": _F,
           "iterations": _I, "solve_time": _F, "objective": _F}  # fmt: skip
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
_SIMULATION_OPTIONAL = {"horizon_needed": _F, "reason": _S}
_MAP = dict(_STABILITY)
_REGION = {"s1": _F, "s2": _F, "feasible": _B, "margin": _F, "decay_rate": _F, "status": _S}
_PLAN = {"indices": _I, "status": _S, "message": _S, "force_bound": _F, "total_force": _F,
         "best_s": _F}  # fmt: skip
_REFINEMENT = {"object": _S, "combination": _I, "success": _B, "message": _S, "margin": _F,
               "decay_rate": _F, "design": _S}  # fmt: skip
_SCALARS = {"mass", "inertia", "alpha", "beta", "gamma", "delta", "margin", "certified",
            "decay_rate", "residual", "iterations", "solve_time", "objective", "force_closure",
            "epsilon", "epsilon_torque_scale", "verdict", "rate", "predicted_rate", "success",
            "wall_time", "horizon_needed", "reason"}  # fmt: skip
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


def _declared(ds: h5py.Dataset) -> int:
    """Bytes ``ds`` takes in memory once read, by its declared shape (strings: the pointers)."""
    return int(np.prod(ds.shape, dtype=object)) * int(ds.dtype.itemsize) if ds.shape else 0


def _check_storage(path: Path, f: h5py.File) -> None:
    """No external links, external storage, virtual datasets or unknown filters anywhere.

    And the sizes: no dataset declares more than :data:`MAX_DATASET_BYTES`, and all
    together no more than :data:`MAX_DECLARED_BYTES` + :data:`MAX_EXPANSION` × the
    file's size, so every read of a file is bounded by what its size allows.
    """
    total = [0]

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
        size = _declared(obj)
        if size > MAX_DATASET_BYTES:
            raise _bad(path, f"{obj.name} declares shape {obj.shape} of {obj.dtype}, "
                       f"{_mib(size)}; a reader reads at most {_mib(MAX_DATASET_BYTES)} "
                       "a dataset")  # fmt: skip
        total[0] += size

    visit("/", f)
    f.visititems(visit)
    on_disk = path.stat().st_size if path.exists() else 0
    allowed = MAX_DECLARED_BYTES + MAX_EXPANSION * on_disk
    if total[0] > allowed:
        raise _bad(path, f"its datasets declare {_mib(total[0])} in a file of {_mib(on_disk)}; "
                   f"a reader reads at most {_mib(MAX_DECLARED_BYTES)} + {MAX_EXPANSION} x "
                   "the file's size")  # fmt: skip


def _mib(n: int) -> str:
    return f"{n / 2**20:.3g} MiB"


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
    for key in _ROOT_OPTIONAL_TEXT:
        value = L.read_attr(f, key)
        if value is not None and not isinstance(value, str):
            raise _bad(path, f"the root attribute {key} is {type(value).__name__}, not text")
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
                _check_rows(path, g, tuple(_TABLE), g["done"].shape[:2], MAX_TABLE_WIDTH)
                combos = f["combinations"].get(key)
                if isinstance(combos, h5py.Group) and "indices" in combos:
                    m = combos["indices"].shape[:1]
                    if g["done"].shape[:1] != m:
                        raise _bad(path, f"{g.name}/done has shape {g['done'].shape}, not one "
                                   f"row per combination of /combinations/{key} {m}")  # fmt: skip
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
        sim = g["simulation"]
        _check_members(path, sim, {**_SIMULATION, **_SIMULATION_OPTIONAL},
                       optional=_SIMULATION_OPTIONAL, scalars=True)  # fmt: skip
        n_t = sim["t"].shape[0] if sim["t"].ndim == 1 else -1
        if not 0 <= n_t <= MAX_TRACE_SAMPLES:
            raise _bad(path, f"{sim.name}/t has shape {sim['t'].shape}, not at most "
                       f"{MAX_TRACE_SAMPLES} time samples")  # fmt: skip
        for name, shape in (("q", (n_t, n)), ("qd", (n_t, n)), ("dn", (n_t, k)),
                            ("slipping", (n_t, k)), ("perturbation", (n,))):  # fmt: skip
            _shape(path, sim, name, shape)


def _check_rows(path: Path, g: h5py.Group, names, rows: tuple[int, ...], width: int) -> None:
    """Every field of a table has the table's leading shape ``rows``, and at most one more
    axis of at most ``width`` entries."""
    for name in names:
        shape = g[name].shape
        if (
            shape[: len(rows)] != rows
            or len(shape) > len(rows) + 1
            or any(n > width for n in shape[len(rows) :])
        ):
            raise _bad(path, f"{g.name}/{name} has shape {shape}, not the table's rows "
                       f"{rows} with at most one more axis of at most {width}")  # fmt: skip
