"""The results writer: one self-describing HDF5 file per study run, crash-safe.

Private module of :mod:`codesign.results` (see there and ``results/README.md``
for the layout): :class:`ResultsWriter`'s life cycle (create, resume, commit,
complete, close), its work units and its log. Its declarations are in
:mod:`codesign.results._declare`, its products in :mod:`codesign.results._products`,
the units' records in :mod:`codesign.results._units` and the storage underneath
(images, atomic commits, the journal) in :mod:`codesign.results._storage`.

Import convention::

    import codesign as cds
    from codesign.results import ResultsWriter
"""

from __future__ import annotations

import time
import uuid
from collections.abc import Iterable
from pathlib import Path

import h5py
import numpy as np

import codesign
from codesign.errors import ResultsError, RunInterrupted
from codesign.results import _layout as L
from codesign.results import _storage as S
from codesign.results._declare import Declarations
from codesign.results._products import Products
from codesign.results._units import (
    RESERVED_NAMES,
    FeasibilityRow,
    TableShape,
    read_units,
    replay,
    single_line,
    store_log,
    store_units,
    unit_record,
)

__all__ = [
    "COMMIT_INTERVAL",
    "COMMIT_SHARE",
    "RESERVED_NAMES",
    "FeasibilityRow",
    "ResultsWriter",
    "replay",
]

_GROUPS = ("object", "combinations", "feasibility", "designs", "maps", "timings")

COMMIT_INTERVAL = 10.0
"""Least time between two periodic commits of a run's file [s] (see :class:`ResultsWriter`)."""
COMMIT_SHARE = 0.05
"""Most of the run's time that periodic commits may take (a big file commits less often)."""


class ResultsWriter(Declarations, Products):
    """Writer of one results file (HDF5), as a context manager.

    Create the file, declare the objects and their combinations, start the
    feasibility tables, append the work units chunk by chunk (each journalled),
    then write designs, maps and timings, and call :meth:`complete` last::

        with ResultsWriter(path, study.source_text, study.name) as out:
            out.write_object("ellipse", boundary, mass=m, inertia=I, pose=pose)
            out.write_combinations("ellipse", combos, stage)
            out.start_feasibility(model, cell_lower, cell_upper, cells)
            for records in chunks:
                out.append_feasibility(records)   # journalled, committed periodically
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
    topology : tuple of (str, str), optional
        ``(path, source)`` of the topology module the study gives by path: its
        absolute path and its text, stored as the root attributes
        ``topology_path`` and ``topology_source`` so that the file rebuilds its
        designs where that path does not exist (never without trust:
        :func:`codesign.app.stored.load_study`).

    Raises
    ------
    FileExistsError
        ``path`` exists and ``overwrite`` is False.
    codesign.errors.ResultsError
        ``study_text``, ``name`` or a ``topology`` entry is not a str, or another run
        is writing ``path``.
    """

    def __init__(self, path, study_text: str, name: str, *, overwrite: bool = False,
                 topology: tuple[str, str] | None = None):  # fmt: skip
        path = Path(path)
        if not isinstance(study_text, str):
            raise ResultsError(f"ResultsWriter: study_text must be a str, got {type(study_text)}")
        if topology is not None and not (
            len(topology) == 2 and all(isinstance(x, str) for x in topology)
        ):
            raise ResultsError(f"ResultsWriter: topology must be (path, source) text, got "
                               f"{type(topology).__name__}")  # fmt: skip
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
        journal = S.Journal.acquire(path)
        try:
            if taken():
                raise FileExistsError(
                    f"ResultsWriter: {path} was created by someone else meanwhile"
                )
            run_id = uuid.uuid4().hex
            journal.reset(run_id)
            journal.session()
            S.remove_temporaries(path)
            f = S.memory_file()
            f.attrs["format_version"] = L.FORMAT_VERSION
            f.attrs["codesign_version"] = codesign.__version__
            f.attrs["git_hash"] = L.git_hash()
            f.attrs["study_toml"] = study_text
            f.attrs["study_name"] = name
            if topology is not None:
                f.attrs["topology_path"], f.attrs["topology_source"] = topology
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

    def _attach(self, f: h5py.File, path: Path, resumed: bool, journal: S.Journal) -> None:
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
        journal = S.Journal.acquire(path)
        f = None
        try:
            try:
                f = S.memory_file(path.read_bytes())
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
            S.remove_temporaries(path)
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
        S.commit_image(self._f, self.path, create=create)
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
        rows = np.asarray(combinations, dtype=int).reshape(-1)
        return read_units(self._table(scenario), scenario, rows)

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
        shapes: dict = {}

        def table(scenario) -> TableShape:  # each table's shape read once per chunk
            if scenario not in shapes:
                name = self._scenario(scenario)
                shapes[scenario] = TableShape.of(name, self._table(name))
            return shapes[scenario]

        units = [unit_record(row, table) for row in rows]
        if not units:
            return 0
        seq = self._journal.append({"op": "units", "units": units})
        store_units(f, units)
        f.attrs["journal_seq"] = seq
        self._changed()
        return len(units)

    def note(self, key: str, text: str) -> None:
        """Record a root attribute about the run itself (e.g. ``forced_resume``)."""
        key = L.check_name("note", "key", key)
        if key in ("status", "study_toml", "format_version", "created", "finished",
                   "topology_path", "topology_source"):  # fmt: skip
            raise ResultsError(f"note: {key!r} is managed by the writer")
        self._writable().attrs[key] = single_line(text, 2000)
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
        store_log(f, lines)
        f.attrs["journal_seq"] = seq
        self._changed()
        return len(lines)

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
        f.attrs["status"] = f"{L.STATUS_FAILED}: {single_line(reason)}"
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
