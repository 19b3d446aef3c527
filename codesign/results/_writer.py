"""The results writer: one self-describing HDF5 file per study run, written chunk by chunk.

Private module of :mod:`codesign.results` (see there and ``results/README.md``
for the layout).

Import convention::

    import codesign as cds
    from codesign.results import ResultsWriter
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import time
import uuid
from collections import defaultdict
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import h5py
import numpy as np

import codesign
from codesign.errors import ResultsError, RunInterrupted
from codesign.results import _layout as L
from codesign.results._design import check_bundle, design_record, fill_bundle, fill_design

__all__ = [
    "COMMIT_INTERVAL",
    "COMMIT_SHARE",
    "RESERVED_NAMES",
    "FeasibilityRow",
    "ResultsWriter",
    "replay",
]

RESERVED_NAMES = frozenset(
    {"dimension_names", "dimension_units", "cells", "cell_lower", "cell_upper", "edges",
     "dimension", "cell"}
)  # fmt: skip
"""Names a scenario may not have (they are members of ``/feasibility``)."""

_GROUPS = ("object", "combinations", "feasibility", "designs", "maps", "timings")
XY = ("x", "y")
"""Values of the ``xy`` scale: the components of planar vectors."""
_count = itertools.count()


@dataclass(frozen=True)
class FeasibilityRow:
    """Outcome of one work unit, a (scenario, combination, cell) of Algorithm 6.1.

    :meth:`ResultsWriter.append_feasibility` accepts these or any object with the
    same attribute names (e.g. :class:`codesign.synthesis.CellRecord`); the
    attributes with defaults may be missing there.

    Parameters
    ----------
    scenario : int or str
        Index (order of :meth:`ResultsWriter.write_object`) or name of the object.
    combination : int
        Row of the scenario's ``/combinations`` table.
    cell : int
        Dimension cell (row of ``/feasibility/cell_lower``).
    success : bool
        Feasible: IPOPT converged and the numeric re-verification passed.
    status : str
        IPOPT's return status, ``Verification_Failed`` or ``Unreachable``.
    message : str
        Why it is not a success.
    iterations, attempts : int
        IPOPT iterations and NLP starts.
    solve_time : float
        Wall time [s].
    objective : float
        NLP objective (its units depend on the objective chosen).
    margin : float
        Criterion margin m [-].
    decay_rate : float
        −max Re λ(A) [1/s].
    certified : bool
        The criterion certifies the grasp.
    reach_residual : float
        Pad-placement residual of the reach search [m].
    dims, q_g, gains, dn, slopes, f_n, f_t, tau_star : array_like or None
        The last attempt's point: dimensions [m], joints [rad or m], gains, penetrations
        [m], slopes [-], forces [N], feed-forward torques [N·m or N]; None = NaN.
    """

    scenario: int | str
    combination: int
    cell: int
    success: bool
    status: str
    message: str = ""
    iterations: int = 0
    attempts: int = 0
    solve_time: float = math.nan
    objective: float = math.nan
    margin: float = math.nan
    decay_rate: float = math.nan
    certified: bool = False
    reach_residual: float = math.nan
    dims: Any = None
    q_g: Any = None
    gains: Any = None
    dn: Any = None
    slopes: Any = None
    f_n: Any = None
    f_t: Any = None
    tau_star: Any = None


# per-cell scalar tables: (dataset, row attribute, kind, units)
_SCALARS = (
    ("feasible", "success", "bool", "1"),
    ("certified", "certified", "bool", "1"),
    ("margin", "margin", "float", "1"),
    ("decay_rate", "decay_rate", "float", "1/s"),
    ("status", "status", "str", ""),
    ("message", "message", "str", ""),
    ("iterations", "iterations", "int", "1"),
    ("attempts", "attempts", "int", "1"),
    ("solve_time", "solve_time", "float", "s"),
    ("objective", "objective", "float", None),  # the objective_units of start_feasibility
    ("reach_residual", "reach_residual", "float", "m"),
)
_VECTORS = ("dims", "q_g", "gains", "dn", "slopes", "f_n", "f_t", "tau_star")
_FIELDS = dataclasses.fields(FeasibilityRow)
_REQUIRED = tuple(f.name for f in _FIELDS if f.default is dataclasses.MISSING)
_DEFAULTS = {f.name: f.default for f in _FIELDS if f.default is not dataclasses.MISSING}


def _single_line(text: str, limit: int = 400) -> str:
    text = " ".join(str(text).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


_CAST = {"bool": bool, "int": int, "float": L.optional_float, "str": str}

COMMIT_INTERVAL = 10.0
"""Least time between two periodic commits of a run's file [s] (see :class:`ResultsWriter`)."""
COMMIT_SHARE = 0.05
"""Most of the run's time that periodic commits may take (a big file commits less often)."""


def _store_units(f: h5py.File, units: list[dict]) -> None:
    """Write checked units (journal records) into the tables of ``f``, ``done`` last."""
    groups: dict[str, list] = defaultdict(list)
    for unit in units:
        groups[unit["scenario"]].append(unit)
    for name, group in groups.items():
        g = f["feasibility"][name]
        lo = min(u["combination"] for u in group)
        hi = max(u["combination"] for u in group) + 1
        for ds, _, kind, _ in _SCALARS:
            block = g[ds].asstr()[lo:hi] if kind == "str" else g[ds][lo:hi]
            block = np.array(block, dtype=object if kind == "str" else block.dtype)
            for u in group:
                block[u["combination"] - lo, u["cell"]] = u["values"][ds]
            g[ds][lo:hi] = block
        for ds in _VECTORS:
            block = g[ds][lo:hi]
            for u in group:
                block[u["combination"] - lo, u["cell"]] = np.asarray(u["values"][ds], dtype=float)
            g[ds][lo:hi] = block
        done = g["done"][lo:hi]
        for u in group:
            done[u["combination"] - lo, u["cell"]] = True
        g["done"][lo:hi] = done


def _store_log(f: h5py.File, lines: list[str]) -> None:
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
            _store_units(f, [u for u in record["units"] if _fits(f, u)])
        elif record.get("op") == "log":
            _store_log(f, [str(line) for line in record["lines"]])
        last = seq  # a record this version does not know is skipped
    f.attrs["journal_seq"] = last
    return last


class ResultsWriter:
    """Writer of one results file (HDF5), as a context manager.

    Create the file, declare the objects and their combinations, start the
    feasibility tables, append the work units chunk by chunk, then write designs,
    maps and timings, and call :meth:`complete` last::

        with ResultsWriter(path, study.source_text, study.name) as out:
            out.write_object("ellipse", boundary, mass=m, inertia=I, pose=pose)
            out.write_combinations("ellipse", combos, stage)
            out.start_feasibility(model, cell_lower, cell_upper, cells)
            for records in chunks:
                out.append_feasibility(records)   # flushed after every chunk
            out.write_design("best", result, model, simulation)
            out.write_map("best_kpas_kdas", gain_map, design="best")
            out.write_timings(total=12.3)
            out.complete()

    The root attribute ``status`` is ``"running"`` until :meth:`complete`; an
    exception inside the ``with`` block sets ``"failed: <reason>"`` (a
    :class:`~codesign.errors.RunInterrupted` sets ``"interrupted"``) and
    re-raises; a killed process leaves ``"running"``. :meth:`resume` reopens such
    a file.

    **Crash safety.** The file on disk is never modified in place. The writer
    holds it in memory and *commits* it — writes a complete image to a temporary
    file beside it, syncs it, and renames it over the file — on creation, on
    resume, after :meth:`start_feasibility`, every :data:`COMMIT_INTERVAL`
    seconds at most (and never more than :data:`COMMIT_SHARE` of the time), and
    on :meth:`close` / :meth:`complete`. What must survive a kill in between —
    each work unit of :meth:`append_feasibility` and each :meth:`append_log` — is
    first appended to the journal ``<file>.journal`` (checksummed records,
    synced one by one) and only then to the tables in memory. A process killed
    at any instruction thus leaves the last committed file, intact, and a journal
    whose last record may be torn; :meth:`resume` (and :func:`codesign.results.open`)
    fold the journal's valid records into the file, and a torn record's unit is
    simply not done. Designs, maps and timings are committed with the next commit
    (a resumed run writes them again). The journal is also the writer's lock: a
    second writer of the same file fails at once. It is deleted when the writer
    closes with everything committed.

    Parameters
    ----------
    path : str or Path
        The file to create (parent folders are made).
    study_text : str
        The verbatim study TOML (root attribute ``study_toml``).
    name : str
        Study name (root attribute ``study_name``).
    overwrite : bool
        Replace an existing file; otherwise an existing file is an error.

    Raises
    ------
    FileExistsError
        ``path`` exists and ``overwrite`` is False.
    codesign.errors.ResultsError
        ``study_text`` or ``name`` is not a str, or another run is writing ``path``.
    """

    def __init__(self, path, study_text: str, name: str, *, overwrite: bool = False):
        path = Path(path)
        if not isinstance(study_text, str):
            raise ResultsError(f"ResultsWriter: study_text must be a str, got {type(study_text)}")
        if not isinstance(name, str) or not name:
            raise ResultsError(f"ResultsWriter: name must be a non-empty str, got {name!r}")

        def taken() -> bool:  # an empty file is the placeholder of a creation that died
            return not overwrite and path.exists() and path.stat().st_size > 0

        if taken():
            raise FileExistsError(
                f"ResultsWriter: {path} exists; pass overwrite=True to replace it or "
                f"ResultsWriter.resume({str(path)!r}) to continue it"
            )
        path.parent.mkdir(parents=True, exist_ok=True)
        journal = L.Journal.acquire(path)
        try:
            if taken():
                raise FileExistsError(
                    f"ResultsWriter: {path} was created by someone else meanwhile"
                )
            run_id = uuid.uuid4().hex
            journal.reset(run_id)
            journal.session()
            L.remove_temporaries(path)
            f = L.memory_file()
            f.attrs["format_version"] = L.FORMAT_VERSION
            f.attrs["codesign_version"] = codesign.__version__
            f.attrs["git_hash"] = L.git_hash()
            f.attrs["study_toml"] = study_text
            f.attrs["study_name"] = name
            f.attrs["created"] = L.utc_now()
            f.attrs["resumed_at"] = ""
            f.attrs["finished"] = ""
            f.attrs["status"] = L.STATUS_RUNNING
            f.attrs["NX_class"] = "NXroot"
            f.attrs["run_id"] = run_id
            f.attrs["journal_seq"] = 0
            for group in _GROUPS:
                f.create_group(group)
            f["maps"].attrs["NX_class"] = "NXcollection"
            self._attach(f, path, resumed=False, journal=journal)
            empty = path.exists()  # a dead creation's placeholder, replaced below
            try:
                self._commit(create=not (overwrite or empty))
            except FileExistsError as exc:
                raise FileExistsError(
                    f"ResultsWriter: {path} was created by someone else meanwhile"
                ) from exc
        except BaseException:
            journal.release()
            raise

    def _attach(self, f: h5py.File, path: Path, resumed: bool, journal: L.Journal) -> None:
        self._f = f
        self.path = path
        self.resumed = resumed
        self._journal = journal
        self._committed_at = time.monotonic()
        self._commit_cost = 0.0
        self._dirty = True
        objects = f["object"]
        order = sorted(objects, key=lambda n: int(objects[n].attrs["index"]))
        self._scenarios = list(order)

    @classmethod
    def resume(cls, path) -> ResultsWriter:
        """Reopen a file that is not complete (``running``, ``interrupted``, ``failed: …``).

        The journal's valid records (the units and log lines stored since the
        file's last commit) are folded into the file first; a unit whose record
        is torn or missing is simply not done. Re-declaring objects, combinations
        and the feasibility tables checks them against the stored ones (an error
        if the study changed) and writes nothing; :meth:`done` and
        :meth:`pending` tell which work units are stored; designs and maps
        written again replace the stored ones.

        Raises
        ------
        FileNotFoundError
            No such file.
        ValueError
            Not a codesign results file, another format version (a file of another
            layout cannot be continued in this one), or the run is already complete.
        codesign.errors.ResultsError
            Another run is writing the file.
        """
        path = Path(path)
        if not path.exists():
            raise FileNotFoundError(f"ResultsWriter.resume: no file {path}")
        journal = L.Journal.acquire(path)
        f = None
        try:
            try:
                f = L.memory_file(path.read_bytes())
            except OSError as exc:
                raise ResultsError(
                    f"ResultsWriter.resume: {path} is not an HDF5 file ({exc})"
                ) from exc
            version = L.read_attr(f, "format_version")
            if version is None or str(version) != L.FORMAT_VERSION:
                raise ResultsError(
                    f"ResultsWriter.resume: {path} has format_version {version!r}, this "
                    f"codesign writes {L.FORMAT_VERSION}; a run cannot continue in another "
                    "layout (run it again without resume)"
                )
            status = L.read_attr(f, "status", "")
            if status == L.STATUS_COMPLETE:
                journal.release(remove=True)  # a complete file's journal is stale
                raise ResultsError(f"ResultsWriter.resume: {path} is already complete")
            run_id = L.read_attr(f, "run_id", "")
            if not run_id:
                run_id = uuid.uuid4().hex
                f.attrs["run_id"] = run_id
            folded = int(L.read_attr(f, "journal_seq", 0))
            records = journal.load(run_id)
            journal.seq = max(journal.seq, folded)
            replay(f, records, folded)
            journal.session()
            L.remove_temporaries(path)
            f.attrs["status"] = L.STATUS_RUNNING
            f.attrs["resumed_at"] = L.utc_now()
            f.attrs["finished"] = ""
            writer = cls.__new__(cls)
            writer._attach(f, path, resumed=True, journal=journal)
            writer._commit()
        except BaseException:
            if f is not None and f.id.valid:
                f.close()
            journal.release()
            raise
        return writer

    # ---- commits -----------------------------------------------------------

    def _commit(self, *, create: bool = False) -> None:
        """Store the in-memory file atomically (see the class notes)."""
        start = time.monotonic()
        L.commit_image(self._f, self.path, create=create)
        self._committed_at = time.monotonic()
        self._commit_cost = self._committed_at - start
        self._dirty = False

    def _changed(self) -> None:
        """Note a change in memory; commit it if the last commit is old enough."""
        self._dirty = True
        wait = max(COMMIT_INTERVAL, self._commit_cost / COMMIT_SHARE)
        if time.monotonic() - self._committed_at >= wait:
            self._commit()

    # ---- state -------------------------------------------------------------

    @property
    def status(self) -> str:
        """The root attribute ``status``."""
        return L.read_attr(self._file, "status")

    @property
    def scenarios(self) -> tuple[str, ...]:
        """Names of the declared objects, in index order."""
        return tuple(self._scenarios)

    @property
    def _file(self) -> h5py.File:
        if not self._f.id.valid:
            raise ResultsError(f"ResultsWriter: {self.path} is closed")
        return self._f

    def _writable(self) -> h5py.File:
        f = self._file
        if L.read_attr(f, "status") == L.STATUS_COMPLETE:
            raise ResultsError(
                f"ResultsWriter: {self.path} is complete; nothing more may be written"
            )
        return f

    def _scenario(self, scenario) -> str:
        if isinstance(scenario, int | np.integer) and not isinstance(scenario, bool):
            if not 0 <= int(scenario) < len(self._scenarios):
                raise ResultsError(
                    f"ResultsWriter: scenario index {scenario} out of range; declared "
                    f"{self._scenarios}"
                )
            return self._scenarios[int(scenario)]
        if scenario not in self._scenarios:
            raise ResultsError(
                f"ResultsWriter: unknown scenario {scenario!r}; declared {self._scenarios} "
                "(write_object first)"
            )
        return scenario

    def _declare(self, parent: str, name: str, fill, *, subset: bool = False) -> bool:
        """Create ``/parent/name`` with ``fill(group)``, or on resume check it is unchanged.

        Returns True if it was written now.
        """
        f = self._writable()
        if name not in f[parent]:
            fill(f[parent].create_group(name))
            self._dirty = True
            return True
        if not self.resumed:
            raise ResultsError(f"ResultsWriter: /{parent}/{name} is already written")
        with h5py.File(
            f"codesign-scratch-{next(_count)}.h5", "w", driver="core", backing_store=False
        ) as scratch:
            fill(scratch.create_group(name))
            if not L.groups_equal(scratch[name], f[parent][name], subset=subset):
                raise ResultsError(
                    f"ResultsWriter.resume: /{parent}/{name} in {self.path} differs from the "
                    "one declared now; the study or the code changed since the interrupted run"
                )
        return False

    def _replace(self, parent: str, name: str) -> h5py.Group:
        f = self._writable()
        if name in f[parent]:
            if not self.resumed:
                raise ResultsError(f"ResultsWriter: /{parent}/{name} is already written")
            del f[parent][name]
        return f[parent].create_group(name)

    # ---- objects and combinations -----------------------------------------

    def write_object(
        self, name: str, boundary, *, mass: float, inertia: float, pose, centroid=(0.0, 0.0),
        wrench=(0.0, 0.0, 0.0), gravity=(0.0, 0.0), description: str = "",
    ) -> int:  # fmt: skip
        """Declare an object (scenario) and store its boundary samples: ``/object/<name>``.

        Parameters
        ----------
        name : str
            Object name (unique; not one of :data:`RESERVED_NAMES`).
        boundary : codesign.objects.Boundary
            Samples in the body frame (origin at the centre of mass).
        mass : float
            Mass [kg].
        inertia : float
            Inertia about the centre of mass [kg·m²].
        pose : array_like (3,)
            Pose ``(dx, dy, θ)`` of the body frame in the world [m, m, rad].
        centroid : array_like (2,)
            Centre of mass in the shape's own frame [m].
        wrench : array_like (3,)
            External force [N] and moment [N·m], world frame.
        gravity : array_like (2,)
            Gravitational acceleration [m/s²], world frame.
        description : str
            The shape, e.g. ``boundary.shape_name``.

        Returns
        -------
        int
            The scenario index (rows of :meth:`append_feasibility` may use it).
        """
        name = L.check_name("write_object", "name", name)
        if name in RESERVED_NAMES:
            raise ResultsError(
                f"write_object: name {name!r} is reserved ({sorted(RESERVED_NAMES)})"
            )
        index = self._scenarios.index(name) if name in self._scenarios else len(self._scenarios)
        values = {}
        given = {"pose": pose, "centroid": centroid, "wrench": wrench, "gravity": gravity}
        for key, unit, dim in (("pose", ("m", "m", "rad"), "pose_component"),
                               ("centroid", ("m", "m"), "xy"),
                               ("wrench", ("N", "N", "N*m"), "wrench_component"),
                               ("gravity", ("m/s^2", "m/s^2"), "xy")):  # fmt: skip
            v = np.asarray(given[key], dtype=float).reshape(-1)
            if v.shape != (len(unit),) or not np.all(np.isfinite(v)):
                raise ResultsError(
                    f"write_object: {key} must be {len(unit)} finite numbers "
                    f"[{', '.join(unit)}], got {v}"
                )
            values[key] = (v, unit, dim)
        for key, value, unit in (("mass", mass, "kg"), ("inertia", inertia, "kg*m^2")):
            if not (math.isfinite(float(value)) and float(value) > 0):
                raise ResultsError(
                    f"write_object: {key} must be finite and > 0 [{unit}], got {value}"
                )

        def fill(g: h5py.Group) -> None:
            g.attrs["index"] = index
            g.attrs["description"] = str(description or getattr(boundary, "shape_name", ""))
            g.attrs["frame"] = "body"
            L.scale(g, "sample", np.arange(np.asarray(boundary.s).shape[0]), "1")
            L.scale(g, "xy", XY, "")
            L.scale(g, "pose_component", ("dx", "dy", "theta"), "")
            L.scale(g, "wrench_component", ("f_x", "f_y", "m_z"), "")
            per, vec = ("sample",), ("sample", "xy")
            L.put(g, "s", boundary.s, "1", dims=per)
            L.put(g, "points", boundary.points, "m", dims=vec)
            L.put(g, "normals", boundary.normals, "1", dims=vec)
            L.put(g, "curvature", boundary.curvature, "1/m", dims=per)
            L.put(g, "rho", boundary.rho, "m", dims=per)
            L.put(g, "centres", boundary.centres, "m", dims=vec)
            L.put(g, "kind", np.asarray(boundary.kind, dtype=str), "", dims=per)
            L.put(g, "mass", float(mass), "kg")
            L.put(g, "inertia", float(inertia), "kg*m^2")
            for key, (v, unit, dim) in values.items():
                L.put(g, key, v, unit, dims=(dim,))

        self._declare("object", name, fill)
        if name not in self._scenarios:
            self._scenarios.append(name)
        return index

    def write_combinations(self, scenario, combinations, force_stage) -> None:
        """Store the enumerated combinations and their force stage: ``/combinations/<name>``.

        Parameters
        ----------
        scenario : int or str
            A declared object.
        combinations : codesign.planning.CombinationSet or alike
            ``indices`` (m, k) sample indices (column i → pad i), ``kept`` (m,)
            passed the pre-selection, ``reasons`` (m,) why not.
        force_stage : codesign.planning.ForceStage or alike
            ``feasible, status, reason, objective`` (m,), ``f_n, f_t, dn, slopes``
            (m, k), ``forces, pad_centres, approach`` (m, k, 2), body frame.
        """
        name = self._scenario(scenario)
        idx = np.asarray(combinations.indices, dtype=np.int64)
        if idx.ndim != 2:
            raise ResultsError(f"write_combinations: indices must be (m, k), got {idx.shape}")
        m, k = idx.shape
        shapes = {
            "kept": (m,), "reasons": (m,), "feasible": (m,), "status": (m,), "reason": (m,),
            "objective": (m,), "f_n": (m, k), "f_t": (m, k), "dn": (m, k), "slopes": (m, k),
            "forces": (m, k, 2), "pad_centres": (m, k, 2), "approach": (m, k, 2),
        }  # fmt: skip
        data = {}
        for key, shape in shapes.items():
            source = combinations if key in ("kept", "reasons") else force_stage
            value = np.asarray(getattr(source, key))
            if value.shape != shape:
                raise ResultsError(
                    f"write_combinations: {key} must have shape {shape}, got {value.shape}"
                )
            data[key] = value

        def fill(g: h5py.Group) -> None:
            g.attrs["mu_eff"] = float(getattr(force_stage, "mu_eff", math.nan))
            g.attrs["frame"] = "body"
            L.scale(g, "combination", np.arange(m), "1")
            L.scale(g, "contact", np.arange(k), "1")
            L.scale(g, "xy", XY, "")
            row, per, vec = ("combination",), ("combination", "contact"), (
                "combination", "contact", "xy")  # fmt: skip
            L.put(g, "indices", idx, "1", dims=per)
            L.put(g, "preselected", data["kept"].astype(bool), "1", dims=row)
            L.put(g, "preselect_reason", data["reasons"].astype(str), "", dims=row)
            L.put(g, "force_feasible", data["feasible"].astype(bool), "1", dims=row)
            L.put(g, "force_status", data["status"].astype(str), "", dims=row)
            L.put(g, "force_reason", data["reason"].astype(str), "", dims=row)
            L.put(g, "objective", data["objective"], "N^2", dims=row)
            L.put(g, "f_n", data["f_n"], "N", dims=per)
            L.put(g, "f_t", data["f_t"], "N", dims=per)
            L.put(g, "forces", data["forces"], "N", dims=vec)
            L.put(g, "dn", data["dn"], "m", dims=per)
            L.put(g, "c", data["slopes"], "1", dims=per)
            L.put(g, "pad_centres", data["pad_centres"], "m", dims=vec)
            L.put(g, "approach", data["approach"], "1", dims=vec)

        self._declare("combinations", name, fill)

    # ---- feasibility -------------------------------------------------------

    def start_feasibility(
        self, model, cell_lower, cell_upper, cells, *, objective_units: str = "1"
    ) -> None:
        """Create the combination × cell tables of every declared object: ``/feasibility``.

        Each table is preallocated with one entry per work unit (combination,
        cell) and a ``done`` mask, so the rows are in canonical order whatever
        order the units arrive in. Declare every object (:meth:`write_object`,
        :meth:`write_combinations`) before calling it.

        Parameters
        ----------
        model : codesign.model.GraspModel
            Names and units of dimensions, joints and gains, and k.
        cell_lower, cell_upper : array_like (n_cells, n_dims)
            Dimension bounds of every cell [dimension units].
        cells : sequence of int (n_dims,)
            Cells per dimension; the cells must be the Cartesian product of the
            per-dimension intervals in C order (the last dimension fastest).
        objective_units : str
            Units of the NLP objective: ``"1"`` (the NLP's objectives are scaled to
            be dimensionless) except ``"m^2"`` for ``min_size`` (Σ dims²).
        """
        from codesign.maps import gain_units

        topo = model.topology
        nd, n_g, k = topo.n_dims, model.n_g, model.k
        lower = np.asarray(cell_lower, dtype=float)
        upper = np.asarray(cell_upper, dtype=float)
        counts = np.asarray(cells, dtype=np.int64).reshape(-1)
        n_cells = int(np.prod(counts)) if counts.size else 1
        if lower.shape != (n_cells, nd) or upper.shape != (n_cells, nd):
            raise ResultsError(
                f"start_feasibility: cell_lower and cell_upper must be ({n_cells}, {nd}) for "
                f"cells={counts.tolist()}, got {lower.shape} and {upper.shape}"
            )
        if counts.shape != (nd,) or np.any(counts < 1):
            raise ResultsError(
                f"start_feasibility: cells must be {nd} integers >= 1, got {cells!r}"
            )
        edges = []
        for d in range(nd):
            e = np.concatenate([np.unique(lower[:, d]), np.unique(upper[:, d])[-1:]])
            if e.size != counts[d] + 1:
                raise ResultsError(
                    f"start_feasibility: dimension {topo.dimension_names[d]!r} has "
                    f"{e.size - 1} distinct intervals, cells says {counts[d]}"
                )
            edges.append(e)
        grid = np.array(list(itertools.product(*(range(c) for c in counts)))).reshape(-1, nd)
        expect_lo = np.array([[edges[d][i] for d, i in enumerate(row)] for row in grid])
        expect_hi = np.array([[edges[d][i + 1] for d, i in enumerate(row)] for row in grid])
        if not (np.array_equal(expect_lo, lower) and np.array_equal(expect_hi, upper)):
            raise ResultsError(
                "start_feasibility: the cells are not the Cartesian product of the per-"
                "dimension intervals in C order (last dimension fastest)"
            )
        dim_units = tuple(d.unit for d in topo.dimensions)
        joint_units = L.coordinate_units(topo)[3:]
        torque_units = L.force_units(topo)[3:]
        names = topo.dimension_names
        per_cell = ("cell", "dimension")

        def header(g: h5py.Group) -> None:
            L.scale(g, "dimension", np.array(names, dtype=str), "")
            L.scale(g, "cell", np.arange(n_cells), "1")
            L.put(g, "dimension_names", np.array(names, dtype=str), "", dims=("dimension",))
            L.put(g, "dimension_units", np.array(dim_units, dtype=str), "", dims=("dimension",))
            L.put(g, "cells", counts, "1", dims=("dimension",))
            L.put(g, "cell_lower", lower, dim_units, dims=per_cell, components=names)
            L.put(g, "cell_upper", upper, dim_units, dims=per_cell, components=names)
            eg = g.create_group("edges")
            for d, e in enumerate(edges):
                L.scale(eg, names[d], e, dim_units[d])

        f = self._writable()
        if "cell_lower" not in f["feasibility"]:
            header(f["feasibility"])
        elif not self.resumed:
            raise ResultsError("ResultsWriter: /feasibility is already started")
        else:
            with h5py.File(
                f"codesign-scratch-{next(_count)}.h5", "w", driver="core", backing_store=False
            ) as scratch:
                header(scratch)
                if not L.groups_equal(scratch["/"], f["feasibility"], subset=True):
                    raise ResultsError(
                        f"ResultsWriter.resume: /feasibility in {self.path} has other cells "
                        "than declared now; the study changed since the interrupted run"
                    )
        # per-entry vectors: (entries, units, names, dimension scale)
        vectors = {
            "dims": (nd, dim_units, names, "dimension"),
            "q_g": (n_g, joint_units, topo.joint_names, "joint"),
            "gains": (model.controller.n_gains, gain_units(model), model.controller.gain_names,
                      "gain"),
            "dn": (k, "m", topo.pad_names, "contact"),
            "slopes": (k, "1", topo.pad_names, "contact"),
            "f_n": (k, "N", topo.pad_names, "contact"),
            "f_t": (k, "N", topo.pad_names, "contact"),
            "tau_star": (n_g, torque_units, topo.joint_names, "joint"),
        }  # fmt: skip
        if not isinstance(objective_units, str):
            raise ResultsError(
                f"start_feasibility: objective_units must be a str, got {objective_units!r}"
            )
        for name in self._scenarios:
            if name not in f["combinations"]:
                raise ResultsError(f"start_feasibility: write_combinations({name!r}, ...) first")
            m = f["combinations"][name]["indices"].shape[0]

            def tables(g: h5py.Group, m=m) -> None:
                g.attrs["n_units"] = m * n_cells
                L.scale(g, "combination", np.arange(m), "1")
                L.scale(g, "cell", np.arange(n_cells), "1")
                L.scale(g, "dimension", np.array(names, dtype=str), "")
                L.scale(g, "joint", np.array(topo.joint_names, dtype=str), "")
                L.scale(g, "gain", np.array(model.controller.gain_names, dtype=str), "")
                L.scale(g, "contact", np.arange(k), "1")
                unit_dims = ("combination", "cell")
                L.create_table(g, "done", (m, n_cells), "bool", "1", unit_dims)
                for ds, _, kind, unit in _SCALARS:
                    unit = objective_units if unit is None else unit
                    L.create_table(g, ds, (m, n_cells), kind, unit, unit_dims)
                for ds, (n, unit, labels, dim) in vectors.items():
                    L.create_table(g, ds, (m, n_cells, n), "float", unit, (*unit_dims, dim))
                    g[ds].attrs["components"] = list(labels)

            if name not in f["feasibility"]:
                tables(f["feasibility"].create_group(name))
            else:
                g = f["feasibility"][name]
                if g["done"].shape != (m, n_cells) or g["dims"].shape != (m, n_cells, nd):
                    raise ResultsError(
                        f"ResultsWriter.resume: /feasibility/{name} has shape {g['done'].shape},"
                        f" expected {(m, n_cells)}"
                    )
        self._commit()  # the tables exist on disk before the first unit is journalled

    def _table(self, scenario) -> h5py.Group:
        name = self._scenario(scenario)
        f = self._file
        if name not in f["feasibility"]:
            raise ResultsError("ResultsWriter: start_feasibility(...) first")
        return f["feasibility"][name]

    def done(self, scenario) -> np.ndarray:
        """Which work units (combination, cell) of ``scenario`` are stored, bool (m, n_cells)."""
        return np.array(self._table(scenario)["done"][()], dtype=bool)

    def pending(self, scenario) -> np.ndarray:
        """Combination indices of ``scenario`` with some cell not stored yet."""
        return np.flatnonzero(~self.done(scenario).all(axis=1))

    def stored_rows(self, scenario, combinations) -> list[dict] | None:
        """The stored units of some combinations (every cell), for resuming a run.

        Parameters
        ----------
        scenario : int or str
            The object (index or name).
        combinations : array_like of int
            Combination rows of the work unit.

        Returns
        -------
        list of dict or None
            One dict per (combination, cell), in that order, with the attributes of
            :class:`FeasibilityRow` (``scenario`` as the index given); None if any of
            those units is not stored yet.
        """
        g = self._table(scenario)
        rows = np.asarray(combinations, dtype=int).reshape(-1)
        done = np.asarray(g["done"][()], dtype=bool)
        if rows.size and not done[rows].all():
            return None
        n_cells = done.shape[1]
        scalars = {}
        for ds, attr, kind, _ in _SCALARS:
            data = g[ds].asstr()[()] if kind == "str" else g[ds][()]
            scalars[attr] = (data, kind)
        vectors = {ds: g[ds][()] for ds in _VECTORS}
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

    def append_feasibility(self, rows: Iterable) -> int:
        """Store a chunk of work units at their (scenario, combination, cell).

        The chunk is checked, appended to the journal as one record (synced to
        disk: from then on it survives a kill) and then written to the tables,
        with the ``done`` flag of each unit. Storing a unit again replaces it.

        Parameters
        ----------
        rows : iterable of FeasibilityRow (or objects with its attributes)

        Returns
        -------
        int
            Number of units written.
        """
        f = self._writable()
        units = []
        for row in rows:
            missing = [a for a in _REQUIRED if not hasattr(row, a)]
            if missing:
                raise ResultsError(f"append_feasibility: a row lacks {missing}: {row!r}")
            name = self._scenario(row.scenario)
            g = self._table(name)
            m, n_cells = g["done"].shape
            j, c = int(row.combination), int(row.cell)
            if not (0 <= j < m and 0 <= c < n_cells):
                raise ResultsError(
                    f"append_feasibility: unit (combination {j}, cell {c}) of "
                    f"{name!r} outside its ({m}, {n_cells}) table"
                )
            values = {}
            for ds, attr, kind, _ in _SCALARS:
                values[ds] = _CAST[kind](getattr(row, attr, _DEFAULTS.get(attr)))
            for ds in _VECTORS:
                n = g[ds].shape[2]
                value = getattr(row, ds, None)
                v = np.full(n, np.nan) if value is None else np.asarray(value, dtype=float)
                if v.shape != (n,):
                    raise ResultsError(
                        f"append_feasibility: {ds} of unit ({j}, {c}) of {name!r} must have "
                        f"{n} entries, got shape {v.shape}"
                    )
                values[ds] = [float(x) for x in v]
            units.append({"scenario": name, "combination": j, "cell": c, "values": values})
        if not units:
            return 0
        seq = self._journal.append({"op": "units", "units": units})
        _store_units(f, units)
        f.attrs["journal_seq"] = seq
        self._changed()
        return len(units)

    # ---- designs, maps, timings ---------------------------------------------

    def write_design(
        self, design_id, result, model, simulation=None, *, scenario=None,
        combination: int = -1, cell: int = -1, objective_units: str = "1",
    ) -> None:  # fmt: skip
        """Store a design and everything needed to check it: ``/designs/<id>``.

        The linearisation, eigenvalues and contact state are recomputed from
        ``result.point`` with ``model``; the per-contact data (object-frame point
        and normal, curvature, pad radius, δn, δt, c, forces, stiffness, and the
        contact law's parameters) suffice to rebuild the object block of Kp
        without codesign (see ``results/README.md``).

        Parameters
        ----------
        design_id : str or int
            Group name.
        result : codesign.nlp.CodesignResult
            The design; ``result.point`` must be set.
        model : codesign.model.GraspModel
            The model the design was solved with.
        simulation : codesign.stability.SimulationResult, optional
            The nonlinear check.
        scenario : int or str, optional
            The object the design grasps.
        combination, cell : int
            Its combination and cell (-1: none).
        objective_units : str
            Units of ``result.objective`` (see :meth:`start_feasibility`).

        Notes
        -----
        The design also stores the classical grasp quality of its contacts
        (``force_closure`` and the Ferrari–Canny ``epsilon``, computed by
        :func:`codesign.forces.grasp_quality` from the stored body-frame contact
        points, outward normals and the contact law's μ).
        """
        name = L.check_name("write_design", "design_id", design_id)
        if result.point is None:
            raise ResultsError(f"write_design: result.point of design {name!r} is None")
        record = design_record(result, model)  # computed before anything is replaced
        scen = "" if scenario is None else self._scenario(scenario)
        g = self._replace("designs", name)
        try:
            fill_design(g, record, result, model, simulation, scen, int(combination), int(cell),
                        objective_units=str(objective_units))  # fmt: skip
        except BaseException:  # never leave a half-written design behind
            del self._file["designs"][name]
            raise
        self._changed()

    def write_map(self, name, gain_map, *, design=None) -> None:
        """Store a stability map on its grid: ``/maps/<name>``.

        The axes are 1-D datasets named after the gains and made HDF5 dimension
        scales; every value on the grid has them attached, so xarray (engine
        h5netcdf), h5web and HDFView show named axes. The group is a NeXus
        ``NXdata`` with ``signal = "margin"``, so h5web and silx plot it.

        Parameters
        ----------
        name : str
            Group name.
        gain_map : codesign.maps.GainMap
            Anything with ``to_arrays() -> ArrayBundle``.
        design : str, optional
            The design the map goes through.
        """
        name = L.check_name("write_map", "name", name)
        design = "" if design is None else L.check_name("write_map", "design", design)
        bundle = gain_map.to_arrays()
        check_bundle(bundle)
        fill_bundle(self._replace("maps", name), bundle, design=design)
        L.mark_nexus_parent(self._file, self._file["maps"], name)
        self._changed()

    def write_region_map(self, name, region_map) -> None:
        """Store a grasp-region map over the contact positions: ``/regions/<name>``.

        Parameters
        ----------
        name : str
            Group name.
        region_map : codesign.planning.GraspRegionMap
            Anything with ``to_arrays() -> ArrayBundle`` on the axes ``s1``, ``s2``.
        """
        name = L.check_name("write_region_map", "name", name)
        bundle = region_map.to_arrays()
        check_bundle(bundle, "write_region_map")
        self._writable().require_group("regions")
        fill_bundle(self._replace("regions", name), bundle)
        L.mark_nexus_parent(self._file, self._file["regions"], name)
        self._changed()

    def note(self, key: str, text: str) -> None:
        """Record a root attribute about the run itself (e.g. ``forced_resume``)."""
        key = L.check_name("note", "key", key)
        if key in ("status", "study_toml", "format_version", "created", "finished"):
            raise ResultsError(f"note: {key!r} is managed by the writer")
        self._writable().attrs[key] = _single_line(text, 2000)
        self._changed()

    def append_log(self, text: str) -> int:
        """Append what the solvers printed (one entry per non-empty line) to ``/log/text``.

        CasADi's and IPOPT's warnings are kept with the results instead of being
        lost in (or breaking) the terminal's progress bar. Returns the lines added.
        """
        lines = [line.rstrip() for line in str(text).splitlines() if line.strip()]
        if not lines:
            return 0
        f = self._writable()
        seq = self._journal.append({"op": "log", "lines": lines})
        _store_log(f, lines)
        f.attrs["journal_seq"] = seq
        self._changed()
        return len(lines)

    @staticmethod
    def _k(plan) -> int:
        """Contacts per combination of a plan (its best grasp's, or the table's columns)."""
        if plan.best is not None:
            return len(plan.best.s)
        shape = np.shape(plan.combinations)
        return int(shape[1]) if len(shape) == 2 else 0

    def write_plan(self, scenario, plan, design: str = "") -> None:
        """Store Algorithm 6.2's outcome for one object: ``/plan/<object>``.

        Parameters
        ----------
        scenario : str
            The object (written with :meth:`write_object` first).
        plan : codesign.planning.PlanResult
            Every combination's status and message, the force stage's bound and
            the verified total force [N²], the best grasp.
        design : str
            The design id the best grasp was stored as (``""`` if none).
        """
        name = self._scenario(scenario)
        f = self._writable()
        plans = f.require_group("plan")
        if name in plans:
            if not self.resumed:
                raise ResultsError(f"ResultsWriter: /plan/{name} is already written")
            del plans[name]
        g = plans.create_group(name)
        best = plan.best
        for key, value in (("success", bool(plan.success)), ("reason", _single_line(plan.reason)),
                           ("mode", str(plan.mode)), ("n_solves", int(plan.n_solves)),
                           ("design", str(design)),
                           ("best", -1 if best is None else int(best.combination))):  # fmt: skip
            g.attrs[key] = value
        indices = np.asarray(plan.combinations, dtype=np.int64).reshape(-1, self._k(plan))
        L.scale(g, "combination", np.arange(indices.shape[0], dtype=np.int64), "1")
        L.scale(g, "contact", np.arange(indices.shape[1], dtype=np.int64), "1")
        on = {"dims": ("combination",)}
        L.put(g, "indices", indices, "1", dims=("combination", "contact"))
        L.put(g, "status", np.asarray(plan.status, dtype=str), "", **on)
        L.put(g, "message", np.array([_single_line(m) for m in plan.message], dtype=str), "",
              **on)  # fmt: skip
        L.put(g, "force_bound", np.asarray(plan.force_bound, dtype=float), "N^2", **on)
        L.put(g, "total_force", np.asarray(plan.total_force, dtype=float), "N^2", **on)
        best_s = np.full(indices.shape[1], np.nan) if best is None else np.asarray(best.s, float)
        L.put(g, "best_s", best_s, "1", dims=("contact",))
        self._changed()

    def write_refinement(self, refined, designs: Mapping[int, str] | None = None) -> None:
        """Store the refinement's outcome per object: ``/refinement``.

        Every scenario of the refined design is recorded — served or not — with
        its object, combination, verdict and why, so a study that cannot serve
        all its objects says precisely which and why (no design is written for
        an unserved scenario).

        Parameters
        ----------
        refined : codesign.synthesis.RefinedDesign
        designs : mapping, optional
            Scenario position in ``refined.scenarios`` → the design id it was stored as.
        """
        designs = dict(designs or {})
        f = self._writable()
        if "refinement" in f:
            if not self.resumed:
                raise ResultsError("ResultsWriter: /refinement is already written")
            del f["refinement"]
        g = f.create_group("refinement")
        for key, value in (("method", refined.method), ("status", refined.status),
                           ("message", _single_line(refined.message, 2000)),
                           ("success", bool(refined.success)), ("cell", int(refined.cell)),
                           ("worst_margin", float(refined.worst_margin)),
                           ("iterations", int(refined.iterations))):  # fmt: skip
            g.attrs[key] = value
        cases = refined.scenarios
        L.scale(g, "scenario", np.arange(len(cases), dtype=np.int64), "1")
        on = {"dims": ("scenario",)}
        L.put(g, "object", np.array([c.object_name for c in cases], dtype=str), "", **on)
        L.put(g, "combination", np.array([c.combination for c in cases], dtype=np.int64), "1",
              **on)  # fmt: skip
        L.put(g, "success", np.array([bool(c.success) for c in cases], dtype=bool), "1", **on)
        L.put(g, "message", np.array([_single_line(c.message) for c in cases], dtype=str), "",
              **on)  # fmt: skip
        L.put(g, "margin", np.array([float(c.margin) for c in cases], dtype=float), "1", **on)
        L.put(g, "decay_rate", np.array([float(c.decay_rate) for c in cases], dtype=float),
              "1/s", **on)  # fmt: skip
        L.put(g, "design", np.array([designs.get(i, "") for i in range(len(cases))], dtype=str),
              "", **on)  # fmt: skip
        self._changed()

    def write_timings(self, timings: Mapping[str, float] | None = None, /, **named: float) -> None:
        """Store (or replace) named wall times [s]: ``/timings/<name>``."""
        items = {**(timings or {}), **named}
        g = self._writable()["timings"]
        for key, value in items.items():
            key = L.check_name("write_timings", "name", key)
            seconds = float(value)
            if not (math.isfinite(seconds) and seconds >= 0):
                raise ResultsError(
                    f"write_timings: {key} must be finite and >= 0 [s], got {value!r}"
                )
            if key in g:
                del g[key]
            L.put(g, key, seconds, "s")
        self._changed()

    # ---- the end -------------------------------------------------------------

    def complete(self, *, require_all_units: bool = True) -> None:
        """Mark the run complete (root ``status = "complete"``); call it last.

        Parameters
        ----------
        require_all_units : bool
            Refuse when a started feasibility table has units not stored
            (pass False for searches that stop early, e.g. first-feasible mode).
        """
        f = self._writable()
        if require_all_units:
            for name in self._scenarios:
                if name in f["feasibility"]:
                    done = f["feasibility"][name]["done"][()]
                    if not np.all(done):
                        raise ResultsError(
                            f"complete: {int(np.sum(~done))} of {done.size} work units of "
                            f"{name!r} are not stored (require_all_units=False to accept)"
                        )
        f.attrs["status"] = L.STATUS_COMPLETE
        f.attrs["finished"] = L.utc_now()
        for key in ("run_id", "journal_seq"):  # bookkeeping of an unfinished run only
            if key in f.attrs:
                del f.attrs[key]
        self._commit()
        self._journal.release(remove=True)

    def fail(self, reason: str) -> None:
        """Mark the run failed: root ``status = "failed: <reason>"`` (one line; resumable)."""
        f = self._file
        f.attrs["status"] = f"{L.STATUS_FAILED}: {_single_line(reason)}"
        f.attrs["finished"] = L.utc_now()
        self._dirty = True

    def interrupt(self) -> None:
        """Mark the run stopped on a signal: root ``status = "interrupted"`` (resumable)."""
        f = self._file
        f.attrs["status"] = L.STATUS_INTERRUPTED
        f.attrs["finished"] = L.utc_now()
        self._dirty = True

    def close(self) -> None:
        """Commit what is not committed yet and close the file (the status is left as it is).

        With everything committed the journal is deleted; if the commit fails
        (e.g. the disk is full) the journal is kept and the file stays resumable.
        """
        if not self._f.id.valid:
            self._journal.release()
            return
        try:
            if self._dirty and L.read_attr(self._f, "status") != L.STATUS_COMPLETE:
                self._commit()
        except BaseException:
            self._journal.release()
            raise
        finally:
            self._f.close()
        self._journal.release(remove=True)

    def __enter__(self) -> ResultsWriter:
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        try:
            if exc_type is not None and self._f.id.valid and self.status != L.STATUS_COMPLETE:
                if issubclass(exc_type, RunInterrupted):
                    self.interrupt()
                else:
                    self.fail(f"{exc_type.__name__}: {exc}")
        finally:
            self.close()
        return False
