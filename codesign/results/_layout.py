"""Layout constants and the low-level HDF5 helpers shared by the writer and the reader.

Private module of :mod:`codesign.results`: dataset writing with a ``units``
attribute and named dimensions (HDF5 dimension scales), string and boolean
handling, reading back into read-only numpy arrays, the units of a dataset's
entries (this layout's and the 1.0 layout's conventions), timestamps, the
package's git hash, and the recursive comparison used to make re-declarations on
resume idempotent. The crash-safe storage underneath (in-memory images, atomic
commits, the journal) is :mod:`codesign.results._storage`.

Import convention::

    import codesign as cds
    from codesign import results
"""

from __future__ import annotations

import datetime
import functools
import math
import subprocess
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from codesign._util import frozen
from codesign.errors import ResultsError

__all__ = [
    "FORMAT_VERSION",
    "STATUS_COMPLETE",
    "STATUS_FAILED",
    "STATUS_INTERRUPTED",
    "STATUS_RUNNING",
    "check_name",
    "coordinate_names",
    "coordinate_units",
    "create_table",
    "entry_units",
    "force_units",
    "git_hash",
    "groups_equal",
    "join_units",
    "mark_nexus_parent",
    "matrix_units",
    "optional_float",
    "put",
    "read",
    "read_attr",
    "scale",
    "set_units",
    "units_attr",
    "utc_now",
]

FORMAT_VERSION = "1.3"
"""Layout version written to the root attribute ``format_version`` (major.minor).

1.1 added named dimensions (HDF5 dimension scales) to every dataset, per-entry
units as string-array ``units`` attributes, NeXus attributes on the maps and the
designs' classical quality measures; readers of 1.x open 1.0 files too.
1.2 made runs crash-safe: the status ``interrupted``, the root attributes
``run_id`` and ``journal_seq`` while a run is not complete, and the sidecar
journal ``<file>.journal`` (see ``results/README.md``); a complete 1.2 file has
the groups, datasets and attributes of a 1.1 file.
1.3 stores the source of a topology module given by path (root attributes
``topology_path`` and ``topology_source``), so a file rebuilds its designs where
that path does not exist (with trust), and per-entry units as the string-array
attribute ``entry_units`` (and no ``units``), so every ``units`` attribute is one
unit string.
"""

NEXUS_KEYS = ("NX_class", "signal", "auxiliary_signals", "default")
"""Group attributes written for NeXus viewers (h5web, silx), not part of a view's ``attrs``."""

STATUS_RUNNING = "running"
STATUS_COMPLETE = "complete"
STATUS_FAILED = "failed"
STATUS_INTERRUPTED = "interrupted"
"""A run stopped on SIGINT or SIGTERM at a safe point; resumable like ``running``."""

_STR = h5py.string_dtype("utf-8")
_COMPRESS_ABOVE = 4096  # arrays with more elements are stored chunked and gzip-compressed


def utc_now() -> str:
    """The current time, ISO 8601 in UTC to the second (``2025-01-31T12:00:00+00:00``)."""
    return datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")


@functools.cache
def git_hash() -> str:
    """``git rev-parse HEAD`` of the checkout holding the package, ``"unknown"`` otherwise.

    Read once per process, so every file a process writes records the same code.

    A ``"+dirty"`` suffix marks uncommitted changes to tracked files.
    """
    here = Path(__file__).resolve().parent
    try:
        head = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True, timeout=5
        )
        if head.returncode != 0 or not head.stdout.strip():
            return "unknown"
        dirty = subprocess.run(
            ["git", "diff", "--quiet", "HEAD", "--"], cwd=here, capture_output=True, timeout=5
        )
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return head.stdout.strip() + ("+dirty" if dirty.returncode == 1 else "")


def check_name(owner: str, what: str, name: Any) -> str:
    """A group name: a non-empty str without ``/`` that is not ``.`` (ints are converted)."""
    if isinstance(name, bool) or not isinstance(name, str | int | np.integer):
        raise ResultsError(f"{owner}: {what} must be a str or int, got {name!r}")
    text = str(name)
    if not text or "/" in text or text in (".", ".."):
        raise ResultsError(f"{owner}: {what} must be a non-empty name without '/', got {name!r}")
    return text


def _is_text(arr: np.ndarray) -> bool:
    return arr.dtype.kind in ("U", "S") or (
        arr.dtype == object and all(isinstance(v, str) for v in arr.flat)
    )


def put(
    group: h5py.Group, name: str, data: Any, units, *, dims: Sequence[str] = (), **attrs: Any
) -> h5py.Dataset:
    """Create dataset ``group[name]`` from ``data`` with a ``units`` attribute and named axes.

    Strings become UTF-8 variable-length strings, booleans HDF5's boolean enum,
    complex numbers h5py's ``(r, i)`` compound; numbers keep their dtype (ints as
    int64, floats as float64). Large arrays are chunked and gzip-compressed.

    Parameters
    ----------
    group : h5py.Group
    name : str
    data : array_like or scalar
    units : str or array_like of str
        ``"1"`` for dimensionless numbers, ``""`` for labels and strings; one unit
        per entry of the trailing axes otherwise (see :func:`units_attr`).
    dims : sequence of str
        Names of dimension scales in ``group`` (:func:`scale`), one per axis of
        ``data``, attached to its axes (empty: none).
    **attrs
        Further attributes of the dataset.
    """
    arr = np.asarray(data)
    kwargs: dict[str, Any] = {}
    if _is_text(arr):
        arr = np.array(arr.astype(str), dtype=object)
        kwargs["dtype"] = _STR
    elif arr.dtype.kind == "b":
        arr = arr.astype(bool)
    elif arr.dtype.kind in ("i", "u"):
        arr = arr.astype(np.int64)
    elif arr.dtype.kind == "f":
        arr = arr.astype(np.float64)
    elif arr.dtype.kind == "c":
        arr = arr.astype(np.complex128)
    else:
        raise ResultsError(f"put: cannot store {name!r} of dtype {arr.dtype}")
    if arr.size > _COMPRESS_ABOVE:
        kwargs.update(chunks=True, compression="gzip", shuffle=True)
    ds = group.create_dataset(name, data=arr, **kwargs)
    set_units(ds, units)
    for key, value in attrs.items():
        ds.attrs[key] = value
    attach(ds, group, dims)
    return ds


def attach(ds: h5py.Dataset, group: h5py.Group, dims: Sequence[str]) -> None:
    """Attach the dimension scales ``group[dims[i]]`` to the axes of ``ds``."""
    if not dims:
        return
    if len(dims) != ds.ndim:
        raise ResultsError(f"put: {ds.name} has {ds.ndim} axes, got dimensions {tuple(dims)}")
    for i, dim in enumerate(dims):
        sc = group[dim]
        if sc.shape != (ds.shape[i],):
            raise ResultsError(
                f"put: axis {i} of {ds.name} has length {ds.shape[i]}, the scale {dim!r} {sc.shape}"
            )
        ds.dims[i].attach_scale(sc)


def scale(group: h5py.Group, name: str, values: Any, units: str) -> h5py.Dataset:
    """A 1-D dimension scale ``group[name]`` holding ``values`` (names, indices or values).

    xarray (engine h5netcdf), h5web and HDFView show it as the axis ``name`` of
    every dataset it is attached to (:func:`put` with ``dims``).
    """
    values = np.asarray(values)
    if values.ndim != 1:
        raise ResultsError(f"scale: {name!r} must be 1-D, got shape {values.shape}")
    if values.size == 0 and values.dtype.kind not in "iuf":
        values = np.array([], dtype=object)
        ds = group.create_dataset(name, shape=(0,), dtype=_STR)
        set_units(ds, units)
    else:
        ds = put(group, name, values, units)
    ds.make_scale(name)
    return ds


def units_attr(units) -> str | np.ndarray:
    """The ``units`` attribute for one unit or one unit per entry.

    A str is kept. A sequence (or nested sequences) of units gives their common
    unit when all agree, ``"1"`` when empty, and otherwise an array of str: the
    units of the entries of the dataset's trailing axes (the attribute broadcasts
    against the dataset's shape like a numpy array, e.g. shape (n,) for a vector
    or a table whose last axis has n components, (n, n) for a matrix).
    """
    if isinstance(units, str):
        return units
    arr = np.asarray(units, dtype=object)
    if arr.size == 0:
        return "1"
    flat = [str(u) for u in arr.flat]
    if all(u == flat[0] for u in flat):
        return flat[0]
    return np.array(flat, dtype=object).reshape(arr.shape)


def set_units(obj: h5py.HLObject, units) -> None:
    """Write the units of ``obj`` (see :func:`units_attr`).

    One unit: the string attribute ``units``. Entries of different units (layout
    1.3): the string-array attribute ``entry_units`` over the trailing axes and no
    ``units`` — so every ``units`` attribute is one unit string a units library
    (pint, pint-xarray's ``quantify``) reads as it is.
    """
    value = units_attr(units)
    if isinstance(value, str):
        obj.attrs["units"] = value
        if "entry_units" in obj.attrs:
            del obj.attrs["entry_units"]
    else:
        obj.attrs.create("entry_units", value, dtype=_STR)
        if "units" in obj.attrs:
            del obj.attrs["units"]


def _over(numerator: str, denominator: str) -> str:
    """``numerator/denominator`` with a common factor of a ``*``-product cancelled."""
    parts = numerator.split("*")
    if denominator in parts:
        parts.remove(denominator)
        return "*".join(parts) or "1"
    return f"{numerator}/{denominator}"


def matrix_units(row_units: Sequence[str], column_units: Sequence[str], factor: str = "") -> list:
    """Units (n, m) of a matrix mapping columns to rows: ``row*factor/column`` per entry.

    ``factor`` is ``""``, ``"s"`` (damping) or ``"s^2"`` (mass matrix); a common
    factor such as ``N*m/m`` is cancelled to ``N``.
    """
    return [[_over(f"{r}*{factor}" if factor else r, c) for c in column_units] for r in row_units]


def entry_units(ds: h5py.Dataset) -> str | tuple:
    """The units of a dataset's entries, from either layout version.

    Returns the single unit (str) when every entry shares it; otherwise a tuple
    of units along the last axis (nested tuples for a matrix's (rows, columns)).
    Reads the 1.3 ``entry_units`` attribute, the 1.1/1.2 string-array ``units``
    attribute and the 1.0 conventions: a comma-
    separated list (one unit per entry of the last axis) and
    ``SI: row_units…/column_units`` with ``row_units``/``column_units`` attributes.
    A dataset without a ``units`` attribute is an error.
    """
    if "entry_units" in ds.attrs:  # 1.3: one unit per entry of the trailing axes
        value = read_attr(ds, "entry_units")
        return value if isinstance(value, tuple) else str(value)
    if "units" not in ds.attrs:
        raise ResultsError(f"{ds.name} has no units attribute")
    value = read_attr(ds, "units")
    if isinstance(value, tuple):  # a string array: per entry of the trailing axes
        return value
    text = str(value)
    if text.startswith("SI: row_units") and "row_units" in ds.attrs and "column_units" in ds.attrs:
        rows, cols = read_attr(ds, "row_units"), read_attr(ds, "column_units")
        rest = text[len("SI: row_units") :].split("/column_units")[0]
        factor = rest.lstrip("*")
        return tuple(tuple(row) for row in matrix_units(rows, cols, factor))
    if ", " in text and not text.startswith("SI"):
        return tuple(u.strip() for u in text.split(","))
    return text


def mark_nexus_parent(root: h5py.File, parent: h5py.Group, child: str) -> None:
    """NeXus bookkeeping for a plottable group ``parent/child`` (an ``NXdata``).

    ``parent`` becomes an ``NXcollection`` and the root an ``NXroot`` (unless they
    say otherwise already); their ``default`` attributes point at the first
    plottable group written, so NeXus viewers (h5web) open it by default.
    """
    for obj, cls in ((root, "NXroot"), (parent, "NXcollection")):
        if "NX_class" not in obj.attrs:
            obj.attrs["NX_class"] = cls
    if "default" not in parent.attrs:
        parent.attrs["default"] = child
    if "default" not in root.attrs:
        root.attrs["default"] = parent.name.strip("/")


def create_table(
    group: h5py.Group, name: str, shape: tuple[int, ...], kind: str, units,
    dims: Sequence[str] = (),
) -> h5py.Dataset:  # fmt: skip
    """Preallocated, chunked dataset filled with the neutral value of ``kind``.

    ``kind`` is ``"float"`` (NaN), ``"int"`` (0), ``"bool"`` (False) or ``"str"`` ("");
    ``units`` and ``dims`` as in :func:`put`.
    """
    dtype, fill = {
        "float": (np.float64, np.nan),
        "int": (np.int64, 0),
        "bool": (np.bool_, False),
        "str": (_STR, b""),
    }[kind]
    chunks = tuple(max(1, min(n, 256 if i == 0 else n)) for i, n in enumerate(shape)) or None
    ds = group.create_dataset(
        name,
        shape=shape,
        dtype=dtype,
        fillvalue=fill,
        chunks=chunks if all(shape) else None,
        compression="gzip" if all(shape) else None,
    )
    set_units(ds, units)
    attach(ds, group, dims)
    return ds


def read(ds: h5py.Dataset) -> Any:
    """Dataset contents: a read-only numpy array, or a Python scalar for 0-d data.

    Strings come back as ``str`` (arrays of dtype ``<U``), booleans as ``bool``.
    """
    try:
        if h5py.check_string_dtype(ds.dtype) is not None:
            value = ds.asstr()[()]
            if np.ndim(value) == 0:
                return str(value)
            return frozen(value, dtype=str)
        value = ds[()]
    except (OSError, RuntimeError, KeyError, UnicodeDecodeError) as exc:
        raise _damaged(ds, exc) from None
    if np.ndim(value) == 0:
        return np.asarray(value).item()
    return frozen(value, dtype=None)


def _damaged(obj: h5py.HLObject, exc: BaseException, what: str = "") -> ResultsError:
    """The error for data HDF5 cannot read (damaged bytes): file, object and HDF5's words."""
    try:
        where = f"{obj.file.filename}: {obj.name}"
    except (OSError, RuntimeError, ValueError):
        where = "a results file"
    return ResultsError(f"{where}{what} cannot be read, the file is damaged "
                        f"({' '.join(str(exc).split())})")  # fmt: skip


def read_attr(obj: h5py.HLObject, key: str, default: Any = None) -> Any:
    """Attribute ``key`` as a Python value (str, float, int, bool, tuple or array).

    String arrays come back as tuples of str (nested tuples for 2-D arrays).
    """
    try:
        if key not in obj.attrs:
            return default
        value = obj.attrs[key]
    except (OSError, RuntimeError, KeyError, UnicodeDecodeError) as exc:
        raise _damaged(obj, exc, f" attribute {key!r}") from None
    if isinstance(value, bytes):
        return value.decode()
    if isinstance(value, np.ndarray):
        if value.dtype.kind in ("O", "S", "U"):
            return _text_tuple(value)
        return frozen(value, dtype=None)
    if isinstance(value, np.generic):
        return value.item()
    return value


def _text_tuple(value: np.ndarray) -> tuple:
    if value.ndim > 1:
        return tuple(_text_tuple(row) for row in value)
    return tuple(v.decode() if isinstance(v, bytes) else str(v) for v in value.reshape(-1))


def coordinate_names(topology) -> tuple[str, ...]:
    """Names of the entries of ``q``: ``dx, dy, theta`` then the joints."""
    return ("dx", "dy", "theta", *topology.joint_names)


def coordinate_units(topology) -> tuple[str, ...]:
    """Units of the entries of ``q``: ``m, m, rad`` then ``rad`` or ``m`` per joint."""
    return ("m", "m", "rad", *("rad" if j.kind == "revolute" else "m" for j in topology.joints))


def force_units(topology) -> tuple[str, ...]:
    """Units of the generalised force ``Q``: ``N, N, N*m`` then ``N*m`` or ``N`` per joint."""
    return ("N", "N", "N*m", *("N*m" if j.kind == "revolute" else "N" for j in topology.joints))


def join_units(units: Sequence[str]) -> str:
    """One ``units`` string for a vector: the common unit, or one per entry, comma-separated.

    An empty vector (e.g. the gains of a fixture) gets ``"1"``: ``""`` marks strings only.
    """
    units = tuple(units)
    if not units:
        return "1"
    if units and all(u == units[0] for u in units):
        return units[0]
    return ", ".join(units)


def _values_equal(a: Any, b: Any) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape:
        return False
    if a.dtype.kind in "fc" and b.dtype.kind in "fc":
        return bool(np.array_equal(a, b, equal_nan=True))
    if a.dtype.kind == "O" or b.dtype.kind == "O":
        return [str(x) for x in a.flat] == [str(x) for x in b.flat]
    return bool(np.array_equal(a, b))


_REFERENCE_ATTRS = ("DIMENSION_LIST", "REFERENCE_LIST")  # object references differ per file


def _attrs_equal(a: h5py.HLObject, b: h5py.HLObject, skip: Sequence[str], subset: bool) -> bool:
    keys_a = set(a.attrs) - set(skip) - set(_REFERENCE_ATTRS)
    keys_b = set(b.attrs) - set(skip) - set(_REFERENCE_ATTRS)
    if not (keys_a <= keys_b if subset else keys_a == keys_b):
        return False
    return all(_values_equal(a.attrs[k], b.attrs[k]) for k in keys_a)


def groups_equal(
    a: h5py.Group, b: h5py.Group, skip_attrs: Sequence[str] = (), subset: bool = False
) -> bool:
    """True iff two groups hold the same members, values, dtypes and attributes.

    With ``subset=True`` only the members and attributes of ``a`` are required in
    ``b`` (and must be equal there). Dimension-scale references are not compared.
    """
    if not _attrs_equal(a, b, skip_attrs, subset):
        return False
    if not (set(a) <= set(b) if subset else set(a) == set(b)):
        return False
    for key in a:
        x, y = a[key], b[key]
        if isinstance(x, h5py.Group) != isinstance(y, h5py.Group):
            return False
        if isinstance(x, h5py.Group):
            if not groups_equal(x, y):
                return False
            continue
        if x.shape != y.shape or x.dtype != y.dtype or not _attrs_equal(x, y, (), False):
            return False
        if not _values_equal(x[()], y[()]):
            return False
    return True


def optional_float(value: Any) -> float:
    """``float(value)``, NaN for None."""
    return math.nan if value is None else float(value)
