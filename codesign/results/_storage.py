"""Crash-safe storage of results files: in-memory images, atomic commits, the journal.

Private module of :mod:`codesign.results`. A file being written is held in
memory (:func:`memory_file`) and stored by atomic replacement
(:func:`commit_image`: a complete copy beside it, synced, renamed over it);
what must survive a kill between two commits goes to the append-only,
checksummed journal ``<file>.journal`` (:class:`Journal`, :func:`read_journal`),
which is also the lock of whoever writes the file (see ``results/README.md``).

Import convention::

    from codesign.results import _storage as S
"""

from __future__ import annotations

import contextlib
import itertools
import json
import os
import struct
import weakref
import zlib
from pathlib import Path

try:  # advisory locks (POSIX); elsewhere a second writer is not detected
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None

import h5py

from codesign.errors import ResultsError
from codesign.results import _layout as L
from codesign.results._layout import FORMAT_VERSION, utc_now

__all__ = [
    "JOURNAL_SUFFIX",
    "Journal",
    "commit_image",
    "journal_path",
    "memory_file",
    "read_journal",
    "remove_stale_journal",
    "remove_temporaries",
]

JOURNAL_SUFFIX = ".journal"
"""The journal of ``results/x.h5`` is ``results/x.h5.journal`` (it is also the writer's lock)."""

_MAGIC = b"CDJ1"
_FRAME = struct.Struct("<II")  # payload length, CRC-32 of the payload
_HEAD = len(_MAGIC) + _FRAME.size
_images = itertools.count()


def memory_file(image: bytes | None = None) -> h5py.File:
    """A writable HDF5 file held in memory: empty, or a copy of ``image`` (a file's bytes).

    Nothing is written to disk; :func:`commit_image` stores it. Raises
    :class:`OSError` if ``image`` is not an HDF5 file.
    """
    name = f"codesign-image-{os.getpid()}-{next(_images)}.h5".encode()
    fapl = h5py.h5p.create(h5py.h5p.FILE_ACCESS)
    fapl.set_fapl_core(backing_store=False)
    if image is None:
        fid = h5py.h5f.create(name, h5py.h5f.ACC_EXCL, fapl=fapl)
    else:
        fapl.set_file_image(image)
        fid = h5py.h5f.open(name, h5py.h5f.ACC_RDWR, fapl=fapl)
    return h5py.File(fid)


def _fsync_dir(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:  # pragma: no cover - no directory handles (Windows)
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover - the file system cannot
        pass
    finally:
        os.close(fd)


def _temporary(path: Path) -> Path:
    return path.with_name(f".{path.name}.{os.getpid()}-{next(_images)}.tmp")


def remove_temporaries(path: Path) -> None:
    """Delete the temporary files of commits that died (call it holding the journal's lock)."""
    path = Path(os.path.realpath(path))
    for stale in path.parent.glob(f".{path.name}.*.tmp"):
        try:
            stale.unlink()
        except OSError:
            pass


def named(exc: OSError, path: Path) -> OSError:
    """``exc`` with ``path`` as its file name when it has none (``os.write``'s errors do not).

    ``[Errno 28] No space left on device`` then says which file it was writing.
    """
    if exc.filename is not None or exc.errno is None:
        return exc
    return type(exc)(exc.errno, exc.strerror or str(exc), str(path))


def commit_image(f: h5py.File, path: Path, *, create: bool = False) -> None:
    """Store the in-memory file ``f`` as ``path``, atomically: the old file or the new one.

    The image goes to a temporary file beside ``path``, is synced to disk, and
    then replaces ``path`` in one rename (``create=True``: is linked to ``path``,
    which must not exist — an exclusive creation). A process killed at any point
    leaves ``path`` as it was, and at worst a temporary file that the next
    writer removes (:func:`remove_temporaries`).

    Raises
    ------
    FileExistsError
        ``create`` and ``path`` exists.
    """
    f.flush()
    image = memoryview(f.id.get_file_image())
    path = Path(os.path.realpath(path))  # a symbolic link keeps pointing at the file
    tmp = _temporary(path)
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | getattr(os, "O_CLOEXEC", 0), 0o666)
    try:
        if not create and hasattr(os, "fchmod"):
            with contextlib.suppress(OSError):  # the file keeps its permissions
                os.fchmod(fd, os.stat(path).st_mode & 0o7777)
        while image:
            image = image[os.write(fd, image) :]
        os.fsync(fd)
    except OSError as exc:
        os.close(fd)
        os.unlink(tmp)
        raise named(exc, path) from None
    except BaseException:
        os.close(fd)
        os.unlink(tmp)
        raise
    os.close(fd)
    try:
        if create:
            try:
                os.link(tmp, path)  # fails if path exists: never replaces another run's file
            except FileExistsError:
                raise
            except OSError:  # no hard links here: an exclusive placeholder, then the rename
                os.close(os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
                os.replace(tmp, path)
        else:
            os.replace(tmp, path)
    finally:
        if tmp.exists():
            os.unlink(tmp)
    _fsync_dir(path.parent)


def journal_path(path: Path) -> Path:
    """The journal (and lock) of the results file ``path``: ``<path>.journal``.

    Beside the file itself (symbolic links resolved), so every name of a file
    leads to the same journal and lock.
    """
    path = Path(os.path.realpath(path))
    return path.with_name(path.name + JOURNAL_SUFFIX)


def _parse_journal(data: bytes) -> tuple[list[dict], int]:
    """The valid records of a journal's bytes and where they end (a torn tail is dropped)."""
    records, pos = [], 0
    while pos + _HEAD <= len(data) and data[pos : pos + len(_MAGIC)] == _MAGIC:
        length, crc = _FRAME.unpack_from(data, pos + len(_MAGIC))
        end = pos + _HEAD + length
        payload = data[pos + _HEAD : end]
        if end > len(data) or zlib.crc32(payload) != crc:
            break
        try:
            record = json.loads(payload.decode("utf-8"))
        except ValueError:
            break
        if not isinstance(record, dict) or (not records and record.get("op") != "header"):
            break
        records.append(record)
        pos = end
    return records, pos


def read_journal(path: Path, run_id: str) -> list[dict]:
    """The data records of ``path``'s journal written for the run ``run_id`` (none otherwise).

    Read without a lock: a record being appended meanwhile fails its checksum
    and is left out, as are records of another run (a journal whose header
    names another ``run_id``).
    """
    try:
        data = journal_path(Path(path)).read_bytes()
    except OSError:
        return []
    records, _ = _parse_journal(data)
    if not records or records[0].get("run_id") != run_id:
        return []
    return [r for r in records[1:] if "seq" in r]


class Journal:
    """The append-only journal of a run being written; it is also the run's lock.

    The writer holds an exclusive advisory lock (``flock``) on it while the run
    is open, so a second writer of the same file fails at once; the lock goes
    with the process, however it ends. Records are framed (magic, length, CRC-32)
    UTF-8 JSON, appended and synced one by one: the first is a ``header`` with
    the run's ``run_id``, then ``session`` records (the pid of each writer) and
    the data records, numbered by ``seq``. Use :meth:`acquire`.

    A process forked while a journal is open (a pool worker) closes its copy of
    the descriptor at once, so the lock stays with the writer alone and is gone
    when the writer ends, whatever its workers do meanwhile.
    """

    def __init__(self, path: Path, fd: int):
        self.path = path
        self._fd = fd
        self._end = 0
        self.seq = 0
        """The last ``seq`` written or read."""
        _OPEN_JOURNALS.add(self)

    @classmethod
    def acquire(cls, results: Path) -> Journal:
        """Open and lock the journal of ``results`` (created empty if missing).

        Raises
        ------
        codesign.errors.ResultsError
            Another process holds the lock: another run is writing the file.
        """
        path = journal_path(results)
        flags = os.O_RDWR | os.O_CREAT | getattr(os, "O_CLOEXEC", 0)
        for _ in range(10):
            fd = os.open(path, flags, 0o666)
            if fcntl is None:  # pragma: no cover - Windows: no lock
                return cls(path, fd)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                pid = cls._holder(fd)
                os.close(fd)
                who = f" (pid {pid})" if pid else ""
                raise ResultsError(
                    f"{results} is being written by another codesign run{who}; wait for it to "
                    "end or stop it"
                ) from None
            try:  # the lock counts only if the locked file is still the journal
                ours = os.path.samestat(os.fstat(fd), os.stat(path))
            except FileNotFoundError:
                ours = False
            if ours:
                return cls(path, fd)
            os.close(fd)
        raise ResultsError(f"{results}: cannot lock its journal {path}")  # pragma: no cover

    @staticmethod
    def _holder(fd: int) -> int | None:
        try:
            records, _ = _parse_journal(os.pread(fd, 1 << 24, 0))
        except OSError:  # pragma: no cover
            return None
        pids = [r.get("pid") for r in records if r.get("op") == "session"]
        return pids[-1] if pids else None

    def load(self, run_id: str) -> list[dict]:
        """The data records written for ``run_id``; drops a torn tail, or all if for another run.

        Afterwards the journal ends with its last valid record (appends follow it).
        """
        size = os.fstat(self._fd).st_size
        records, end = _parse_journal(os.pread(self._fd, size, 0)) if size else ([], 0)
        if not records or records[0].get("run_id") != run_id:
            self.reset(run_id)
            return []
        if end != size:
            os.ftruncate(self._fd, end)
        self._end = end
        data = [r for r in records[1:] if "seq" in r]
        self.seq = max([self.seq, *(int(r["seq"]) for r in data)])
        return data

    def reset(self, run_id: str) -> None:
        """Empty the journal and start it for the run ``run_id``."""
        os.ftruncate(self._fd, 0)
        self._end = 0
        self._append({"op": "header", "run_id": run_id, "format_version": FORMAT_VERSION})

    def session(self) -> None:
        """Record this process as the journal's writer (named in a second writer's error)."""
        self._append({"op": "session", "pid": os.getpid(), "at": utc_now()})

    def append(self, record: dict) -> int:
        """Append a data record, numbered with the next ``seq``, synced to disk; return its seq."""
        seq = self.seq + 1
        self._append({**record, "seq": seq})
        self.seq = seq
        return seq

    def _append(self, record: dict) -> None:
        payload = json.dumps(record, ensure_ascii=False, separators=(",", ":")).encode("utf-8")
        frame = memoryview(_MAGIC + _FRAME.pack(len(payload), zlib.crc32(payload)) + payload)
        try:
            os.lseek(self._fd, self._end, os.SEEK_SET)
            while frame:
                frame = frame[os.write(self._fd, frame) :]
            os.fsync(self._fd)
        except BaseException as exc:
            try:  # never leave a torn record in front of later ones
                os.ftruncate(self._fd, self._end)
            except OSError:  # pragma: no cover
                pass
            if isinstance(exc, OSError):
                raise named(exc, self.path) from None
            raise
        self._end += _HEAD + len(payload)

    def release(self, *, remove: bool = False) -> None:
        """Close the journal (and with it the lock); ``remove``: delete it first (idempotent)."""
        if self._fd < 0:
            return
        if remove:
            try:
                os.unlink(self.path)
            except FileNotFoundError:
                pass
        os.close(self._fd)
        self._fd = -1

    @property
    def empty(self) -> bool:
        """The journal holds nothing (e.g. it was created by :meth:`acquire`)."""
        return os.fstat(self._fd).st_size == 0

    @property
    def closed(self) -> bool:
        """The journal was released."""
        return self._fd < 0


_OPEN_JOURNALS: weakref.WeakSet[Journal] = weakref.WeakSet()


def _forget_journals_in_child() -> None:
    """After a fork, in the child: close the inherited journals (the lock is the parent's)."""
    for journal in list(_OPEN_JOURNALS):
        if journal._fd >= 0:
            with contextlib.suppress(OSError):
                os.close(journal._fd)
            journal._fd = -1


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_forget_journals_in_child)


def remove_stale_journal(path) -> bool:
    """Delete the journal (and temporary files) left beside a complete results file.

    A writer killed between its final commit and deleting its journal leaves a
    complete file with a journal beside it; readers ignore it, and this removes
    it, holding the lock as a writer would. Returns True if a journal was removed.

    Raises
    ------
    codesign.errors.ResultsError
        ``path`` is not a complete results file, or a run is writing it.
    """
    path = Path(path)
    journal = journal_path(path)
    if not journal.exists():
        return False
    lock = Journal.acquire(path)  # ResultsError: being written
    try:
        try:
            with h5py.File(path, "r") as f:
                status = L.read_attr(f, "status")
        except OSError as exc:
            raise ResultsError(f"{path}: cannot read its status ({exc})") from None
        if status != L.STATUS_COMPLETE:
            raise ResultsError(
                f"{path}: status {status!r}; only a complete file's journal is stale"
            )
        remove_temporaries(path)
    except BaseException:
        lock.release()
        raise
    lock.release(remove=True)
    return True
