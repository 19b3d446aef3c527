"""Table export of a results file: the feasibility tables and the designs as CSV.

Private module of :mod:`codesign.results` (re-exported there; the ``codesign
export`` verb calls :func:`export_csv`). Reads files of either layout (1.0, 1.1).

Conventions of the CSV files (``results/README.md``, "Table export"): comma-
separated, UTF-8, one header row; every column holding a number that has a unit
says it in the header (``link1_length [m]``, ``kps [N*m/rad]``, ``margin [1]``);
identifiers (``object``, ``id``, ``combination``, ``cell``, ``sample_<pad>``),
booleans (``true``/``false``) and strings have none. Floats are written
exactly (``repr``), ``inf``/``-inf`` as such; NaN and values that do not exist
(a design without a simulation, a quantity a 1.0 file lacks) are empty cells,
and the ``status`` column says why.

Import convention::

    import codesign as cds
    paths = cds.results.export_csv("results/whole_arm_ellipse.h5", "results/tables")
"""

from __future__ import annotations

import csv
import math
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from codesign.results import _layout as L
from codesign.results._reader import open as open_results
from codesign.stability import StabilityRecord
from codesign.synthesis import CellRecord

__all__ = ["NOT_COMPUTED", "export_csv"]

NOT_COMPUTED = "Not_Computed"
"""``status`` of a feasibility row whose work unit is not stored (an interrupted run)."""


def _cell(value: Any) -> str:
    """One CSV cell: floats exactly, NaN/None empty, booleans ``true``/``false``."""
    if value is None:
        return ""
    if isinstance(value, bool | np.bool_):
        return "true" if value else "false"
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        x = float(value)
        return "" if math.isnan(x) else repr(x)
    return str(value)


def _head(name: str, unit: str | None) -> str:
    return name if unit is None else f"{name} [{unit}]"


def _per_entry(ds: h5py.Dataset, n: int) -> tuple[str, ...]:
    """The units of the ``n`` entries of a dataset's last axis."""
    units = L.entry_units(ds)
    if isinstance(units, str):
        return (units,) * n
    units = tuple(str(u) for u in units)
    return units if len(units) == n else (", ".join(units),) * n


def _labels(ds: h5py.Dataset, n: int, fallback: Sequence[str] | None = None) -> tuple[str, ...]:
    """Names of the entries of the last axis: the ``components`` attribute, else 0..n-1."""
    names = L.read_attr(ds, "components")
    if isinstance(names, str):
        names = (names,)
    if names is not None and len(names) == n:
        return tuple(str(x) for x in names)
    if fallback is not None and len(fallback) == n:
        return tuple(str(x) for x in fallback)
    return tuple(str(i) for i in range(n))


def _write(path: Path, header: Sequence[str], rows: Iterable[Sequence[Any]]) -> Path:
    with path.open("w", newline="", encoding="utf-8") as fh:
        out = csv.writer(fh)
        out.writerow(header)
        for row in rows:
            out.writerow([_cell(v) for v in row])
    return path


# ---------------------------------------------------------------------------
# feasibility
# ---------------------------------------------------------------------------

_TABLE_ORDER = ("done", "feasible", "certified", "status", "message", "margin", "decay_rate",
                "iterations", "attempts", "solve_time", "objective", "reach_residual")  # fmt: skip
"""The feasibility export's scalar columns, verdicts first (the CSV format's order): ``done``
and the ``/feasibility`` datasets of every scalar field of the work unit's row."""
_SCALAR_KINDS = {c: kind for c, _, kind, _ in CellRecord.columns(("bool", "int", "float", "str"))}
_TABLE_SCALARS = tuple(  # (dataset, column, has a unit: the row's numbers, not its verdicts)
    (ds, ds, _SCALAR_KINDS.get(ds) in ("int", "float")) for ds in _TABLE_ORDER
)
_TABLE_VECTORS = (  # (dataset, column prefix): every vector field of the row, in its order
    ("dims", ""),
    ("q_g", "q_"),
    ("gains", ""),
    ("dn", "dn_"),
    ("slopes", "c_"),
    ("f_n", "f_n_"),
    ("f_t", "f_t_"),
    ("tau_star", "tau_star_"),
)


def _feasibility_rows(f: h5py.File, objects: Sequence[str]):
    """Header and rows of the feasibility export (one row per object, combination, cell)."""
    feas = f["feasibility"]
    names = tuple(L.read(feas["dimension_names"]))
    dim_units = _per_entry(feas["cell_lower"], len(names))
    lower, upper = feas["cell_lower"][()], feas["cell_upper"][()]
    tables = [o for o in objects if o in feas and isinstance(feas[o], h5py.Group)]
    if not tables:
        return None
    first = feas[tables[0]]
    k = first["dn"].shape[2]
    pads = _labels(first["dn"], k)
    header = ["object", "combination", "cell"]
    header += [f"sample_{p}" for p in pads] + [_head(f"s_{p}", "1") for p in pads]
    header += [_head(f"{d}_lower", u) for d, u in zip(names, dim_units, strict=True)]
    header += [_head(f"{d}_upper", u) for d, u in zip(names, dim_units, strict=True)]
    for ds, column, has_unit in _TABLE_SCALARS:
        header.append(_head(column, L.entry_units(first[ds]) if has_unit else None))
    for ds, prefix in _TABLE_VECTORS:
        n = first[ds].shape[2]
        labels = _labels(first[ds], n, names if ds == "dims" else None)
        units = _per_entry(first[ds], n)
        header += [_head(f"{prefix}{x}", u) for x, u in zip(labels, units, strict=True)]

    def rows():
        for obj in tables:
            g = feas[obj]
            indices = f["combinations"][obj]["indices"][()]
            s = f["object"][obj]["s"][()]
            data = {}
            for ds, _, _ in _TABLE_SCALARS:
                d = g[ds]
                data[ds] = d.asstr()[()] if h5py.check_string_dtype(d.dtype) else d[()]
            vectors = [g[ds][()] for ds, _ in _TABLE_VECTORS]
            m, n_cells = data["done"].shape
            for j in range(m):
                picks = indices[j]
                head = [obj, j]
                for c in range(n_cells):
                    row: list[Any] = [*head, c, *picks.tolist(), *s[picks].tolist()]
                    row += lower[c].tolist() + upper[c].tolist()
                    done = bool(data["done"][j, c])
                    for ds, _, _ in _TABLE_SCALARS:
                        value = data[ds][j, c]
                        if ds == "status" and not done:
                            value = NOT_COMPUTED
                        row.append(value.item() if isinstance(value, np.generic) else value)
                    for v in vectors:
                        row += v[j, c].tolist()
                    yield row

    return header, rows()


# ---------------------------------------------------------------------------
# designs
# ---------------------------------------------------------------------------


def _design_columns(g: h5py.Group, view) -> list[list[tuple[str, Any]]]:
    """(header, value) pairs of one design, by group of columns, in column order."""
    values = (view.id, view.scenario, view.combination if view.combination >= 0 else None,
              view.cell if view.cell >= 0 else None, view.topology, view.controller,
              view.success, view.status, view.message, view.certified,
              view.force_closure)  # fmt: skip
    out: list[tuple[str, Any]] = list(zip(_DESIGN_LABELS, values, strict=True))
    groups = [out]
    for key in _DESIGN_QUANTITIES:
        if key in g:
            out.append((_head(key, L.entry_units(g[key])), getattr(view, key)))
    for ds, labels, prefix in (
        ("dims", view.dimension_names, ""),
        ("gains", view.gain_names, ""),
        ("q", view.coordinate_names, "q_"),
        ("tau_star", view.coordinate_names[3:], "tau_star_"),
    ):
        values = np.asarray(getattr(view, ds), dtype=float).reshape(-1)
        units = _per_entry(g[ds], values.size)
        names = labels if len(labels) == values.size else _labels(g[ds], values.size)
        groups.append([(_head(f"{prefix}{x}", u), v)
                       for x, u, v in zip(names, units, values.tolist(), strict=True)])  # fmt: skip
    out = []
    groups.append(out)
    c = g["contacts"]
    pads = view.contacts.pad_names
    if len(pads) != np.asarray(view.contacts.f_n).size:
        pads = tuple(str(i) for i in range(np.asarray(view.contacts.f_n).size))
    for ds, prefix in (("f_n", "f_n_"), ("f_t", "f_t_"), ("dn", "dn_"), ("c", "c_")):
        unit = L.entry_units(c[ds])
        values = np.asarray(getattr(view.contacts, ds), dtype=float).reshape(-1)
        out += [
            (_head(f"{prefix}{p}", unit), v) for p, v in zip(pads, values.tolist(), strict=True)
        ]
    sim = view.simulation
    out.append(("simulation_verdict", None if sim is None else sim.verdict))
    out.append((_head("simulation_rate", "1/s"), None if sim is None else sim.rate))
    return groups


def export_csv(path, out_dir) -> list[Path]:
    """Write the feasibility tables and the designs of a results file as CSV.

    ``<stem>_feasibility.csv`` (if the run started its feasibility stage) has one
    row per (object, combination, cell), in object, combination, cell order:
    ``object, combination, cell``, the combination's boundary sample per pad
    ``sample_<pad>`` and its arc-length fraction ``s_<pad> [1]``, the cell's
    bounds ``<dimension>_lower/_upper [unit]``, ``done, feasible, certified,
    status, message``, ``margin [1]``, ``decay_rate [1/s]``, ``iterations [1]``,
    ``attempts [1]``, ``solve_time [s]``, ``objective [·]``, ``reach_residual
    [m]``, then the last attempt's point: each dimension ``<dimension> [unit]``,
    joint ``q_<joint> [unit]``, gain ``<gain> [unit]``, and per pad ``dn_<pad>
    [m]``, ``c_<pad> [1]``, ``f_n_<pad> [N]``, ``f_t_<pad> [N]``, then
    ``tau_star_<joint> [unit]``. A unit not stored yet has ``done = false`` and
    ``status = Not_Computed``.

    ``<stem>_designs.csv`` has one row per design: ``id, object, combination,
    cell, topology, controller, success, status, message, certified,
    force_closure``, ``margin [1]``, ``decay_rate [1/s]``, ``alpha [1/s^2]``,
    ``beta [1/s]``, ``gamma [1/s^2]``, ``delta [1/s]``, ``epsilon [1]``,
    ``epsilon_torque_scale [m]``, ``iterations [1]``, ``solve_time [s]``,
    ``objective [·]``, each dimension ``<dimension> [unit]``, gain ``<gain>
    [unit]``, coordinate ``q_<coordinate> [unit]``, feed-forward torque
    ``tau_star_<joint> [unit]``, per pad ``f_n_<pad> [N]``, ``f_t_<pad> [N]``,
    ``dn_<pad> [m]``, ``c_<pad> [1]``, and ``simulation_verdict``,
    ``simulation_rate [1/s]`` (empty without a simulation). Designs of different
    topologies share one file: the columns are the union, in first-seen order,
    and a design's cell is empty where it has no such column.

    Parameters
    ----------
    path : str or Path
        The results file (layout 1.0 or 1.1; an incomplete file warns like
        :func:`codesign.results.open` and exports what it holds).
    out_dir : str or Path
        Folder of the CSV files (created if missing; files of the same name are
        replaced).

    Returns
    -------
    list of Path
        The files written: the feasibility table (if any), then the designs.

    Raises
    ------
    FileNotFoundError
        No such results file.
    codesign.errors.ResultsError
        Not a codesign results file, or another major format version.
    """
    path = Path(path)
    out_dir = Path(out_dir)
    written = []
    with open_results(path) as res:
        f = res._f
        out_dir.mkdir(parents=True, exist_ok=True)
        objects = list(res.objects)
        if "cell_lower" in f["feasibility"]:
            table = _feasibility_rows(f, objects)
            if table is not None:
                header, rows = table
                written.append(_write(out_dir / f"{path.stem}_feasibility.csv", header, rows))
        per_design = [_design_columns(f["designs"][key], view) for key, view in res.designs.items()]
        header: list[str] = []
        for i in range(max((len(d) for d in per_design), default=0)):
            for groups in per_design:  # the union of each group's columns, first seen first
                header += [h for h, _ in groups[i] if h not in header]
        rows = [[{h: v for cols in groups for h, v in cols}.get(h) for h in header]
                for groups in per_design]  # fmt: skip
        if not per_design:
            header = list(_DESIGN_LABELS)
        written.append(_write(out_dir / f"{path.stem}_designs.csv", header, rows))
    return written


_DESIGN_QUANTITIES = (
    *(f.name for f in StabilityRecord.fields() if f.metadata["kind"] == "float"),
    "epsilon", "epsilon_torque_scale", "iterations", "solve_time", "objective",
)  # fmt: skip
"""The designs export's quantity columns: the stability record's quantities (margin, decay
rate, α … δ: its ``certified`` is a leading column), then the design's own numbers."""
_DESIGN_LABELS = ("id", "object", "combination", "cell", "topology", "controller", "success",
                  "status", "message", "certified", "force_closure")  # fmt: skip
"""The leading columns of the designs export (the whole header of a file without designs)."""
