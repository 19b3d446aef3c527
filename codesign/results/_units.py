"""Work units of a results file: the rows, their journal records, and folding them in.

Private module of :mod:`codesign.results`. A work unit (scenario, combination,
cell) of Algorithm 6.1 arrives as a :class:`FeasibilityRow` (the synthesis's
:class:`~codesign.synthesis.CellRecord`, or an object with its attributes), is
checked and turned into a journal record (:func:`unit_record`), and is stored
at its place in the preallocated ``/feasibility`` tables (:func:`store_units`);
:func:`replay` folds a journal's records into an in-memory file (the writer on
resume, the reader on open).

Import convention::

    from codesign.results import FeasibilityRow
"""

from __future__ import annotations

import dataclasses
from collections import defaultdict
from collections.abc import Callable
from typing import Any

import h5py
import numpy as np

from codesign.errors import ResultsError
from codesign.results import _layout as L
from codesign.synthesis import CellRecord

__all__ = [
    "RESERVED_NAMES",
    "SCALARS",
    "VECTORS",
    "FeasibilityRow",
    "TableShape",
    "read_units",
    "replay",
    "single_line",
    "store_log",
    "store_units",
    "unit_record",
]

RESERVED_NAMES = frozenset(
    {"dimension_names", "dimension_units", "cells", "cell_lower", "cell_upper", "edges",
     "dimension", "cell"}
)  # fmt: skip
"""Names a scenario may not have (they are members of ``/feasibility``)."""


FeasibilityRow = CellRecord
"""The outcome of one work unit: :class:`codesign.synthesis.CellRecord`, declared there once.

:meth:`ResultsWriter.append_feasibility` accepts these or any object with the
same attribute names; the attributes with defaults may be missing there.
"""

SCALARS = FeasibilityRow.columns(("bool", "int", "float", "str"))
"""Per-unit scalar tables ``(dataset, row attribute, kind, units)``, one per scalar field
of :data:`FeasibilityRow`, named by :meth:`~codesign.synthesis.CellRecord.columns`
(``success`` is ``feasible``; units None: the ``objective_units`` of ``start_feasibility``)."""
VECTORS = tuple(ds for ds, _, _, _ in FeasibilityRow.columns(("vector",)))
"""Per-unit vector tables, one per vector field of :data:`FeasibilityRow` (named alike)."""
_FIELDS = dataclasses.fields(FeasibilityRow)
_REQUIRED = tuple(f.name for f in _FIELDS if f.default is dataclasses.MISSING)
_DEFAULTS = {f.name: f.default for f in _FIELDS if f.default is not dataclasses.MISSING}


def single_line(text: str, limit: int = 400) -> str:
    """``text`` on one line (whitespace runs become one space), cut to ``limit`` characters."""
    text = " ".join(str(text).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


_CAST = {"bool": bool, "int": int, "float": L.optional_float, "str": str}


def store_units(f: h5py.File, units: list[dict]) -> None:
    """Write checked units (journal records) into the tables of ``f``, ``done`` last."""
    groups: dict[str, list] = defaultdict(list)
    for unit in units:
        groups[unit["scenario"]].append(unit)
    for name, group in groups.items():
        g = f["feasibility"][name]
        lo = min(u["combination"] for u in group)
        hi = max(u["combination"] for u in group) + 1
        for ds, _, kind, _ in SCALARS:
            block = g[ds].asstr()[lo:hi] if kind == "str" else g[ds][lo:hi]
            block = np.array(block, dtype=object if kind == "str" else block.dtype)
            for u in group:
                block[u["combination"] - lo, u["cell"]] = u["values"][ds]
            g[ds][lo:hi] = block
        for ds in VECTORS:
            block = g[ds][lo:hi]
            for u in group:
                block[u["combination"] - lo, u["cell"]] = np.asarray(u["values"][ds], dtype=float)
            g[ds][lo:hi] = block
        done = g["done"][lo:hi]
        for u in group:
            done[u["combination"] - lo, u["cell"]] = True
        g["done"][lo:hi] = done


def store_log(f: h5py.File, lines: list[str]) -> None:
    """Append lines to ``/log`` of ``f`` (created on first use)."""
    if "log" not in f:
        g = f.create_group("log")
        line = g.create_dataset("line", shape=(0,), maxshape=(None,), chunks=(256,),
                                dtype=np.int64)  # fmt: skip
        line.attrs["units"] = "1"
        line.make_scale("line")
        text = g.create_dataset("text", shape=(0,), maxshape=(None,), chunks=(256,),
                                dtype=h5py.string_dtype())  # fmt: skip
        text.attrs["units"] = ""
        text.dims[0].attach_scale(line)
    g = f["log"]
    n = g["text"].shape[0]
    for name in ("line", "text"):
        g[name].resize((n + len(lines),))
    g["line"][n:] = np.arange(n, n + len(lines))
    g["text"][n:] = lines


def _fits(f: h5py.File, unit: dict) -> bool:
    """A journalled unit has a table and a place in it (else it is not done)."""
    g = f["feasibility"].get(unit.get("scenario", ""))
    if not isinstance(g, h5py.Group) or "done" not in g:
        return False
    m, n_cells = g["done"].shape
    return 0 <= unit["combination"] < m and 0 <= unit["cell"] < n_cells


def replay(f: h5py.File, records: list[dict], after: int) -> int:
    """Fold journal records numbered above ``after`` into the in-memory file ``f``.

    Returns the last ``seq`` folded (``after`` if none). Records are applied in
    order; each is a whole unit chunk or a batch of log lines, so a file with
    some records folded is one that the writer could have written.
    """
    last = after
    for record in records:
        seq = int(record["seq"])
        if seq <= last:
            continue
        if record.get("op") == "units":
            store_units(f, [u for u in record["units"] if _fits(f, u)])
        elif record.get("op") == "log":
            store_log(f, [str(line) for line in record["lines"]])
        last = seq  # a record this version does not know is skipped
    f.attrs["journal_seq"] = last
    return last


@dataclasses.dataclass(frozen=True)
class TableShape:
    """What checking a unit needs of a ``/feasibility`` table: its name and sizes.

    ``vectors`` maps each vector dataset to its number of entries per unit.
    """

    name: str
    combinations: int
    cells: int
    vectors: dict

    @classmethod
    def of(cls, name: str, g: h5py.Group) -> TableShape:
        """The shape of table ``g`` (read once: h5py lookups cost ~0.1 ms each)."""
        m, n_cells = g["done"].shape
        return cls(name, m, n_cells, {ds: g[ds].shape[2] for ds in VECTORS})


def unit_record(row, table: Callable[[Any], TableShape]) -> dict:
    """The journal record of one work unit ``row`` (checked).

    ``table(scenario)`` gives the :class:`TableShape` of the scenario's ``/feasibility``
    table.

    Raises
    ------
    codesign.errors.ResultsError
        ``row`` lacks a required attribute, lies outside the table, or a vector
        has the wrong number of entries.
    """
    missing = [a for a in _REQUIRED if not hasattr(row, a)]
    if missing:
        raise ResultsError(f"append_feasibility: a row lacks {missing}: {row!r}")
    shape = table(row.scenario)
    name, m, n_cells = shape.name, shape.combinations, shape.cells
    j, c = int(row.combination), int(row.cell)
    if not (0 <= j < m and 0 <= c < n_cells):
        raise ResultsError(
            f"append_feasibility: unit (combination {j}, cell {c}) of "
            f"{name!r} outside its ({m}, {n_cells}) table"
        )
    values = {}
    for ds, attr, kind, _ in SCALARS:
        values[ds] = _CAST[kind](getattr(row, attr, _DEFAULTS.get(attr)))
    for ds, n in shape.vectors.items():
        value = getattr(row, ds, None)
        v = np.full(n, np.nan) if value is None else np.asarray(value, dtype=float)
        if v.shape != (n,):
            raise ResultsError(
                f"append_feasibility: {ds} of unit ({j}, {c}) of {name!r} must have "
                f"{n} entries, got shape {v.shape}"
            )
        values[ds] = [float(x) for x in v]
    return {"scenario": name, "combination": j, "cell": c, "values": values}


def read_units(g: h5py.Group, scenario, rows: np.ndarray) -> list[dict] | None:
    """The stored units of the combinations ``rows`` of table ``g`` (every cell), or None.

    One dict per (combination, cell) with the attributes of :class:`FeasibilityRow`
    (``scenario`` as given); None if any of those units is not stored.
    """
    done = np.asarray(g["done"][()], dtype=bool)
    if rows.size and not done[rows].all():
        return None
    n_cells = done.shape[1]
    scalars = {}
    for ds, attr, kind, _ in SCALARS:
        data = g[ds].asstr()[()] if kind == "str" else g[ds][()]
        scalars[attr] = (data, kind)
    vectors = {ds: g[ds][()] for ds in VECTORS}
    out = []
    for j in rows.tolist():
        for c in range(n_cells):
            row = {"scenario": scenario, "combination": j, "cell": c}
            for attr, (data, kind) in scalars.items():
                value = data[j, c]
                row[attr] = {"bool": bool, "int": int, "float": float, "str": str}[kind](value)
            for ds, data in vectors.items():
                row[ds] = np.array(data[j, c], dtype=float)
            out.append(row)
    return out
