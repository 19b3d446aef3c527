"""The results reader: typed, frozen views of a results file.

Private module of :mod:`codesign.results` (see there and ``results/README.md``
for the layout).

Import convention::

    import codesign as cds

    with cds.results.open("results/study.h5") as res:
        best = res.designs["best"]
"""

from __future__ import annotations

import types
import warnings
from collections.abc import Mapping
from functools import cached_property
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from codesign.errors import ResultsError
from codesign.results import _layout as L
from codesign.results import _storage as S
from codesign.results._checks import _check_file
from codesign.results._units import replay
from codesign.results._views import (
    CombinationsView,
    ContactsView,
    DesignView,
    FeasibilityTable,
    FeasibilityView,
    MapView,
    ObjectView,
    PlanView,
    RefinementView,
    RegionView,
    SimulationView,
    map_dataset,
)
from codesign.stability import StabilityRecord

__all__ = ["IncompleteResultsWarning", "ResultsFile", "open"]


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


def _stability(g: h5py.Group) -> StabilityRecord:
    """The :class:`~codesign.stability.StabilityRecord` stored in a design or map group."""
    return StabilityRecord.from_values(_fields(g, [f.name for f in StabilityRecord.fields()]))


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
        except (KeyError, RuntimeError, OSError, ValueError, TypeError) as exc:
            self._f.close()
            if isinstance(exc, ResultsError | FileNotFoundError):
                raise
            raise ResultsError(  # HDF5 cannot read an object header: damaged bytes
                f"codesign.results.open: {self.path} is damaged: HDF5 cannot read it "
                f"({' '.join(str(exc).split())})"
            ) from None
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
    def topology_path(self) -> str | None:
        """The topology module's path when the study gave one (absolute), else None."""
        value = self._root("topology_path")
        return value if isinstance(value, str) else None

    @property
    def topology_source(self) -> str | None:
        """The text of the study's topology module given by path (layout 1.3), else None.

        Stored so that the file's designs can be rebuilt where :attr:`topology_path`
        does not exist; it is Python code, which codesign runs only when trusted
        (:func:`codesign.app.stored.load_study`).
        """
        value = self._root("topology_source")
        return value if isinstance(value, str) else None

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
            later = ("horizon_needed", "reason")  # absent from files written before them
            sim = SimulationView(
                message=L.read_attr(s, "message", ""),
                **_fields(s, [f for f in SimulationView.__dataclass_fields__
                              if f != "message" and (f not in later or f in s)]),
            )  # fmt: skip
        keys = ("success", "status", "message", "scenario", "combination", "cell", "topology",
                "controller")  # fmt: skip
        attrs = {k: L.read_attr(g, k) for k in keys}
        names = ("dims", "gains", "q", "tau_star", "D", "Kp", "Kd", "eigenvalues",
                 "equilibrium_residual", "residual", "iterations", "solve_time",
                 "objective")  # fmt: skip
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
            stability=_stability(g),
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
                units=types.MappingProxyType({k: L.entry_units(g[k]) for k in g}),
                attrs=types.MappingProxyType(
                    {k: v for k, v in _attrs(g).items() if k not in ("axes", "design")}
                ),
                stability=_stability(g),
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
