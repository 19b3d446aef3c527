"""One executor interface for the work units of a study: serial, process pool or Dask.

A study is cut into *work units* (chunks of combinations). Each unit is run by a
module-level function ``fn(state, unit)``, where ``state = setup(*setup_args)`` is
the expensive per-process preparation — building the CasADi Functions and IPOPT
solvers of a study — done **once per worker process** and cached there, never
per task (DESIGN.md, "Scale"). The same call runs

- serially in this process (``workers=1``, no pool, easiest to debug),
- on a local :class:`concurrent.futures.ProcessPoolExecutor` (``workers > 1``,
  default: all cores), or
- on a Dask distributed cluster (``scheduler="tcp://host:8786"``, or an existing
  ``distributed.Client`` / ``LocalCluster``),

with the same results in the same order::

    import codesign as cds
    from codesign.parallel import make_executor

    with make_executor(workers=4) as executor:
        results = executor.map_units(
            solve_chunk, chunks, setup=build_solvers, setup_args=(study,),
            on_result=lambda i, r: writer.write(i, r),
        )

Notes
-----
**Pickling.** Everything that crosses to a worker — ``fn``, ``setup``,
``setup_args`` and each unit — is pickled with the standard :mod:`pickle`, in
every executor including the serial one, so that code that works serially also
works on a pool or a cluster. Functions must therefore be importable module-level
functions (no lambdas or closures), and ``setup_args`` and units should be
*descriptions* (a study, a topology, indices of combinations, plain arrays), not
CasADi objects: ``setup`` rebuilds the CasADi Functions in each worker. Workers
import ``fn`` and ``setup`` by module name; pool workers and Dask
``LocalCluster`` workers inherit the parent's :data:`sys.path`, remote Dask
workers need the package installed.

**Once per process.** The state is cached in a module-level dictionary of each
worker process, keyed by the SHA-256 digest of the pickled ``(setup,
setup_args)``, holding the last few keys (least recently used are dropped), so
repeated :meth:`Executor.map_units` calls on the same study reuse the solvers. The
serial executor uses the same cache in the calling process. Two equal
descriptions that pickle to different bytes only cost an extra build.

**No threads for IPOPT.** MUMPS and IPOPT are not thread-safe, so units never run
on threads: the pool runs one unit per process at a time, and every unit (and its
``setup``) runs under a per-process lock, so a Dask worker started with several
threads still runs one unit at a time (start workers with ``--nthreads 1``; a
``LocalCluster`` with ``threads_per_worker=1, processes=True``).

**Start method.** On Linux the pool *forks* its workers when this process runs a
single thread at that moment, and *spawns* them otherwise (and on every other
system): :data:`START_METHOD` ``"auto"``. A forked worker starts at once with
this process's modules and its state cache (:func:`process_state`), so a study
whose solvers the parent built before :meth:`ProcessExecutor.start` pays no
interpreter start, no imports and no build per worker (on the demo study 0.7 s of
its NLP stage's 4.4 s on 2 workers). Forking is unsafe only where another thread
may hold a lock the child needs (Python warns of it from 3.12), hence the
single-thread rule; the native thread pools of OpenBLAS reset themselves at a
fork, and CasADi and IPOPT run none of their own. ``"spawn"`` starts a fresh
interpreter that imports only what the pickled task needs and then builds the
state, about 0.7 s per worker. ``"forkserver"`` is not offered: it freezes
:data:`sys.path` and the preloaded modules when its server first starts, for
every later pool of the process. A forked worker restores the default handling
of SIGTERM (the parent's stop handlers are not its own), forgets any stop
request and closes the results journals it inherited, so the journal's lock
stays the parent's alone (:mod:`codesign.results`).

**Memory allocator.** Before the first unit of every process (this one for
the serial executor, each pool or Dask worker) :func:`codesign._runtime.malloc.tune`
sets glibc's malloc thresholds so that IPOPT's and MUMPS's work arrays are
reused from the heap instead of mapped anew in every solve. This matters most
on Dask: its nanny starts workers with ``MALLOC_TRIM_THRESHOLD_=65536``, which
made the demo study's solves 25–40 % slower. ``CODESIGN_TUNE_MALLOC=0`` turns it
off.

**Workers die with their parent.** Pool workers ignore SIGINT (a terminal's
Ctrl-C reaches the whole process group; the parent decides what it means) and
are started with SIGINT blocked, so not even their start-up sees it. On Linux
each worker asks the kernel for SIGKILL when its parent dies
(``prctl(PR_SET_PDEATHSIG)``); elsewhere a watchdog thread ends it within a
second of its parent's death. An executor left by an exception kills its
workers at once instead of waiting for the units in flight, so a killed or
interrupted run leaves no process behind (nor the pipes they would hold open).

**Stopping.** :attr:`Executor.stop_check`, if set, is called in this process
between units and, while a pool or cluster works, every :data:`POLL_INTERVAL`
seconds; if it raises (e.g. :class:`codesign.errors.RunInterrupted` after a
signal), the remaining units are cancelled and its exception propagates, as
for ``on_result``.
"""

from __future__ import annotations

import abc
import concurrent.futures as cf
import contextlib
import ctypes
import hashlib
import multiprocessing
import numbers
import os
import pickle
import reprlib
import signal
import sys
import threading
import time
from collections import OrderedDict
from collections.abc import Callable, Iterable
from typing import Any
from urllib.parse import urlsplit

from codesign._runtime import interrupt as _interrupt
from codesign._runtime import malloc as _malloc
from codesign.errors import ArgumentError, RunInterrupted

__all__ = [
    "DaskExecutor",
    "Executor",
    "ProcessExecutor",
    "SerialExecutor",
    "SetupError",
    "UnitError",
    "available_cores",
    "make_executor",
    "process_state",
]

START_METHOD = "auto"
"""Default start method of the local process pool: ``"auto"`` (fork on Linux when
single-threaded, else spawn), ``"fork"`` or ``"spawn"`` (see the module Notes)."""

START_METHODS = ("auto", "fork", "spawn")
"""Start methods :class:`ProcessExecutor` accepts."""

STATE_CACHE_SIZE = 4
"""Number of distinct ``(setup, setup_args)`` states each worker process keeps."""

SCHEDULER_SCHEMES = ("tcp", "tls", "ucx", "ws", "wss")
"""Dask address schemes accepted by :func:`make_executor`."""

POLL_INTERVAL = 0.2
"""Seconds between two calls of :attr:`Executor.stop_check` while a pool works [s]."""

_PR_SET_PDEATHSIG = 1  # <linux/prctl.h>


# ---------------------------------------------------------------------------
# errors
# ---------------------------------------------------------------------------


class UnitError(RuntimeError):
    """A work unit raised; re-raised in the parent with the unit's index.

    The original exception (with the worker's traceback) is ``__cause__``.

    Parameters
    ----------
    message : str
        Message naming the unit and the original error.
    index : int
        Position of the failed unit in the ``units`` given to ``map_units``.
    unit : Any
        The failed unit itself.
    """

    def __init__(self, message: str, index: int, unit: Any) -> None:
        super().__init__(message)
        self.index = index
        self.unit = unit

    def __reduce__(self):
        return (type(self), (self.args[0], self.index, self.unit))


class SetupError(RuntimeError):
    """``setup(*setup_args)`` raised in a worker (the cause of a :class:`UnitError`)."""


# ---------------------------------------------------------------------------
# worker side: per-process state cache and the task wrapper
# ---------------------------------------------------------------------------

_STATE_CACHE: OrderedDict[str, Any] = OrderedDict()
_PROCESS_LOCK = threading.RLock()  # one unit (or setup) at a time per process


def _worker_state(key: str, payload: bytes) -> Any:
    """Return this process's state for ``key``, building it from ``payload`` once."""
    if key in _STATE_CACHE:
        _STATE_CACHE.move_to_end(key)
        return _STATE_CACHE[key]
    setup, setup_args = pickle.loads(payload)
    try:
        state = setup(*setup_args)
    except Exception as exc:
        name = getattr(setup, "__qualname__", repr(setup))
        raise SetupError(
            f"setup {name}{reprlib.repr(setup_args)} raised {type(exc).__name__}: {exc}"
        ) from exc
    _STATE_CACHE[key] = state
    while len(_STATE_CACHE) > STATE_CACHE_SIZE:
        _STATE_CACHE.popitem(last=False)
    return state


def process_state(setup: Callable[..., Any], *setup_args: Any) -> Any:
    """``setup(*setup_args)``, built once per process and cached (the one solver cache).

    The same cache the executors' workers use for ``map_units(..., setup=...)``:
    keyed by the SHA-256 digest of the pickled ``(setup, setup_args)``, holding the
    last :data:`STATE_CACHE_SIZE` states. Call it from a unit function (or the
    parent) to reach the process's solvers of a description, e.g.
    ``process_state(build_solvers, spec)``.

    Raises
    ------
    SetupError
        ``setup`` raised.
    codesign.errors.ArgumentError
        ``(setup, setup_args)`` cannot be pickled (no key).
    """
    payload = _check_picklable("(setup, setup_args)", (setup, setup_args))
    with _PROCESS_LOCK:
        return _worker_state(hashlib.sha256(payload).hexdigest(), payload)


def _run_unit(fn: Callable[[Any, Any], Any], unit: Any, key: str | None, payload: Any) -> Any:
    """Task run by every executor: get the process's cached state, apply ``fn``."""
    with _PROCESS_LOCK:
        _malloc.tune()  # once per process: IPOPT's work arrays stay on the heap
        state = None if key is None else _worker_state(key, payload)
        return fn(state, unit)


def _no_op() -> None:
    """The task :meth:`ProcessExecutor.start` submits to start each worker."""


def _parent_death_signal(signum: int) -> bool:
    """Ask the kernel to send ``signum`` to this process when its parent dies (Linux)."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(_PR_SET_PDEATHSIG, signum, 0, 0, 0) == 0
    except (OSError, AttributeError):  # pragma: no cover - no libc prctl
        return False


def _watch_parent(parent: int) -> None:
    """End this process within a second of its parent's death (the portable fallback)."""
    while os.getppid() == parent:
        time.sleep(1.0)
    os._exit(1)


def _worker_init(parent: int) -> None:
    """Initializer of every pool worker: ignore SIGINT, die with the parent ``parent``.

    A forked worker also drops what it inherited of the parent's stop handling:
    SIGTERM's handler (back to the default) and any stop request.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    _interrupt.clear()
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})  # blocked at the start
    if not _parent_death_signal(signal.SIGKILL):
        threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()
    if os.getppid() != parent:  # the parent died before the request took effect
        os._exit(1)


@contextlib.contextmanager
def _sigint_blocked():
    """Block SIGINT in this thread meanwhile (processes started now inherit the mask).

    A SIGINT that arrives meanwhile is delivered when it ends, not lost.
    """
    if not hasattr(signal, "pthread_sigmask"):  # pragma: no cover - Windows
        yield
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def _unit_error(index: int, count: int, unit: Any, exc: BaseException) -> UnitError:
    """Build the parent-side error for unit ``index`` (the caller chains ``exc``)."""
    return UnitError(
        f"unit {index} of {count} ({reprlib.repr(unit)}) failed: {type(exc).__name__}: {exc}",
        index,
        unit,
    )


# ---------------------------------------------------------------------------
# executors
# ---------------------------------------------------------------------------


def _check_picklable(name: str, value: Any) -> bytes:
    try:
        return pickle.dumps(value, protocol=pickle.HIGHEST_PROTOCOL)
    except Exception as exc:
        raise ArgumentError(
            f"map_units: {name} must be picklable (module-level functions and plain "
            f"descriptions, not lambdas or CasADi objects), got {reprlib.repr(value)}: "
            f"{type(exc).__name__}: {exc}"
        ) from exc


class Executor(abc.ABC):
    """Runs the work units of a study; a context manager (``close()`` on exit).

    Build one with :func:`make_executor`. Subclasses differ only in where units
    run; results, their order, ``on_result`` and error reporting are identical.
    """

    _closed: bool = False
    stop_check: Callable[[], None] | None = None
    """Called between units and every :data:`POLL_INTERVAL` s while waiting; may raise to stop."""

    @property
    @abc.abstractmethod
    def n_workers(self) -> int:
        """Number of worker processes that run units concurrently."""

    def map_units(
        self,
        fn: Callable[[Any, Any], Any],
        units: Iterable[Any],
        *,
        setup: Callable[..., Any] | None = None,
        setup_args: tuple = (),
        on_result: Callable[[int, Any], None] | None = None,
    ) -> list:
        """Run ``fn(state, unit)`` for every unit; return the results in unit order.

        Parameters
        ----------
        fn : callable
            Module-level function ``fn(state, unit) -> result``; it and its
            results must be picklable.
        units : iterable
            The work units (picklable descriptions, e.g. chunks of combination
            indices).
        setup : callable, optional
            Module-level function; ``state = setup(*setup_args)`` is built once
            per worker process and cached there (see the module Notes). Without
            it ``state`` is ``None``.
        setup_args : tuple
            Picklable arguments of ``setup`` (e.g. ``(study,)``).
        on_result : callable, optional
            ``on_result(index, result)``, called in this process as each unit
            finishes, in completion order (progress bars, chunk-by-chunk
            writing). If it raises, the remaining units are cancelled and its
            exception propagates unchanged.

        Returns
        -------
        list
            ``[fn(state, unit) for unit in units]``, in the order of ``units``.

        Raises
        ------
        UnitError
            A unit (or ``setup``, as a :class:`SetupError` cause) raised; the
            message names the unit's index and the original error, which is the
            ``__cause__``. The units not yet started are cancelled.
        ValueError
            ``fn``, ``setup`` or ``on_result`` is not callable, ``setup_args`` is
            not a tuple, or ``fn`` / ``(setup, setup_args)`` cannot be pickled.
        RuntimeError
            The executor is closed.
        """
        if self._closed:
            raise RuntimeError(f"map_units: {self!r} is closed")
        if not callable(fn):
            raise ArgumentError(f"map_units: fn must be callable, got {fn!r}")
        if setup is not None and not callable(setup):
            raise ArgumentError(f"map_units: setup must be callable or None, got {setup!r}")
        if not isinstance(setup_args, tuple):
            raise ArgumentError(
                f"map_units: setup_args must be a tuple, got {type(setup_args).__name__}"
            )
        if on_result is not None and not callable(on_result):
            raise ArgumentError(f"map_units: on_result must be callable or None, got {on_result!r}")
        _check_picklable("fn", fn)
        key = payload = None
        if setup is not None:
            payload = _check_picklable("(setup, setup_args)", (setup, setup_args))
            key = hashlib.sha256(payload).hexdigest()
        units = list(units)
        if not units:
            return []
        return self._map(fn, units, key, payload, on_result)

    @abc.abstractmethod
    def _map(
        self,
        fn: Callable[[Any, Any], Any],
        units: list,
        key: str | None,
        payload: bytes | None,
        on_result: Callable[[int, Any], None] | None,
    ) -> list:
        """Run ``_run_unit(fn, unit, key, payload)`` for every unit (checked inputs)."""

    def start(self) -> None:
        """Start the workers now, if the executor has any to start (:class:`ProcessExecutor`).

        A no-op here: this process (serial) or the cluster (Dask) is running already.
        """
        if self._closed:
            raise RuntimeError(f"start: {self!r} is closed")

    def _check_stop(self) -> None:
        if self.stop_check is not None:
            self.stop_check()

    def close(self, *, terminate: bool = False) -> None:
        """Release the workers (idempotent); ``terminate``: kill the units in flight."""
        self._closed = True

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.close(terminate=exc_type is not None)

    def __repr__(self) -> str:
        state = "closed" if self._closed else f"n_workers={self.n_workers}"
        return f"{type(self).__name__}({state})"


class SerialExecutor(Executor):
    """Runs every unit in this process, in order; no pool (``workers=1``)."""

    @property
    def n_workers(self) -> int:
        """Always 1."""
        return 1

    def _map(self, fn, units, key, payload, on_result):
        results = []
        for index, unit in enumerate(units):
            self._check_stop()
            try:
                result = _run_unit(fn, unit, key, payload)
            except RunInterrupted:
                raise  # a stop request reached the unit's solver: not a failure of the unit
            except Exception as exc:
                raise _unit_error(index, len(units), unit, exc) from exc
            results.append(result)
            if on_result is not None:
                on_result(index, result)
        return results


class ProcessExecutor(Executor):
    """A local pool of ``workers`` processes, one unit per process at a time.

    Processes start at :meth:`start` or on the first :meth:`map_units`, and live
    until :meth:`close`, so the per-process state survives across calls. If a
    worker dies (e.g. a crash inside a solver) the pool is broken: the unit is
    reported as a :class:`UnitError` and a new executor is needed.

    Parameters
    ----------
    workers : int
        Number of worker processes (≥ 2).
    start_method : {"auto", "fork", "spawn"}
        How the workers start (see the module Notes): ``"auto"`` forks on Linux
        when this process runs a single thread at :meth:`start`, else spawns.
    """

    def __init__(self, workers: int, start_method: str = START_METHOD) -> None:
        if isinstance(workers, bool) or not isinstance(workers, numbers.Integral) or workers < 2:
            raise ArgumentError(
                f"ProcessExecutor: workers must be an integer >= 2, got {workers!r}"
            )
        if start_method not in START_METHODS:
            raise ArgumentError(
                f"ProcessExecutor: start_method must be one of {START_METHODS}, "
                f"got {start_method!r}"
            )
        if start_method == "fork" and "fork" not in multiprocessing.get_all_start_methods():
            raise ArgumentError("ProcessExecutor: start_method 'fork' is not available here")
        self._workers = int(workers)
        self._requested = start_method
        self._method: str | None = None
        self._pool: cf.ProcessPoolExecutor | None = None

    @property
    def n_workers(self) -> int:
        """Number of worker processes."""
        return self._workers

    @property
    def start_method(self) -> str | None:
        """``"fork"`` or ``"spawn"``: how the workers started (None before :meth:`start`)."""
        return self._method

    def start(self) -> None:
        """Start the worker processes now (idempotent; :meth:`map_units` calls it).

        Forked workers inherit this process's state cache as it is now: build the
        units' state first (``process_state(setup, *setup_args)``) and they never
        build it themselves.

        Raises
        ------
        RuntimeError
            The executor is closed.
        """
        super().start()
        if self._pool is not None:
            return
        method = self._requested
        if method == "auto":
            single = threading.active_count() == 1
            method = "fork" if sys.platform.startswith("linux") and single else "spawn"
        self._method = method
        self._pool = cf.ProcessPoolExecutor(
            max_workers=self._workers, mp_context=multiprocessing.get_context(method),
            initializer=_worker_init, initargs=(os.getpid(),),
        )  # fmt: skip
        with _sigint_blocked():  # workers start here (see the module Notes)
            for _ in range(self._workers):  # one no-op each starts every process now
                self._pool.submit(_no_op)

    def _map(self, fn, units, key, payload, on_result):
        self.start()
        index_of: dict[cf.Future, int] = {}
        results: list = [None] * len(units)
        try:
            with _sigint_blocked():  # a process the pool starts on a submit inherits it
                for index, unit in enumerate(units):
                    index_of[self._pool.submit(_run_unit, fn, unit, key, payload)] = index
            pending = set(index_of)
            while pending:
                finished, pending = cf.wait(pending, timeout=POLL_INTERVAL,
                                            return_when=cf.FIRST_COMPLETED)  # fmt: skip
                for future in sorted(finished, key=index_of.__getitem__):
                    index = index_of[future]
                    exc = future.exception()
                    if exc is not None:
                        raise _unit_error(index, len(units), units[index], exc) from exc
                    results[index] = future.result()
                    if on_result is not None:
                        on_result(index, results[index])
                self._check_stop()
        finally:
            for future in index_of:
                future.cancel()
        return results

    def close(self, *, terminate: bool = False) -> None:
        """Cancel queued units and shut the processes down (idempotent).

        Waits for the units in flight, or with ``terminate`` kills the workers first.
        """
        if not self._closed and self._pool is not None:
            if terminate:
                processes = getattr(self._pool, "_processes", None) or {}
                for process in list(processes.values()):
                    with contextlib.suppress(OSError, AttributeError):
                        process.kill()
            self._pool.shutdown(wait=True, cancel_futures=True)
        super().close()


class DaskExecutor(Executor):
    """Runs units as tasks on a Dask distributed cluster.

    Parameters
    ----------
    client : distributed.Client
        Connected client.
    owns_client : bool
        Whether :meth:`close` closes the client (True when :func:`make_executor`
        created it; a client given by the caller is left open).

    Notes
    -----
    The setup payload is scattered to the workers once per call; each task then
    carries only ``fn``, its unit and the payload's key. ``n_workers`` counts the
    workers connected now (a remote cluster may still be starting).

    A Dask task costs about 3 ms of scheduling and transfer on a local cluster,
    against about 0.2 ms for the process pool (``benchmarks/bench_parallel.py``),
    so units should be chunks of many solves, not single solves.
    """

    def __init__(self, client: Any, owns_client: bool) -> None:
        self._client = client
        self._owns_client = bool(owns_client)

    @property
    def client(self) -> Any:
        """The ``distributed.Client`` the units are submitted through."""
        return self._client

    @property
    def n_workers(self) -> int:
        """Number of Dask workers currently connected to the scheduler."""
        return len(self._client.nthreads())

    def _map(self, fn, units, key, payload, on_result):
        from distributed import as_completed

        client = self._client
        count = len(units)
        shared = None if payload is None else client.scatter(payload, broadcast=True, hash=False)
        futures = client.map(
            _run_unit,
            [fn] * count,
            units,
            [key] * count,
            [shared] * count,
            pure=False,
        )
        index_of = {future.key: index for index, future in enumerate(futures)}
        results: list = [None] * count
        try:
            for future, result in as_completed(futures, with_results=True, raise_errors=False):
                index = index_of[future.key]
                if future.status == "error":
                    exc = future.exception()
                    raise _unit_error(index, count, units[index], exc) from exc
                if future.status != "finished":
                    exc = RuntimeError(f"Dask task ended with status {future.status!r}")
                    raise _unit_error(index, count, units[index], exc) from exc
                results[index] = result
                if on_result is not None:
                    on_result(index, result)
                self._check_stop()
        finally:
            client.cancel([future for future in futures if not future.done()])
        return results

    def close(self, *, terminate: bool = False) -> None:
        """Close the client if this executor created it (idempotent).

        The units still running were cancelled already; ``terminate`` changes nothing.
        """
        if not self._closed and self._owns_client:
            self._client.close()
        super().close()


# ---------------------------------------------------------------------------
# factory
# ---------------------------------------------------------------------------


def available_cores() -> int:
    """Cores this process may use (CPU affinity when known, else ``os.cpu_count()``)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def _check_address(address: str) -> None:
    problem = None
    try:
        parts = urlsplit(address)
        port = parts.port
    except ValueError as exc:
        problem = str(exc)
    else:
        if parts.scheme not in SCHEDULER_SCHEMES:
            problem = f"scheme must be one of {SCHEDULER_SCHEMES}"
        elif not parts.hostname:
            problem = "no host"
        elif port is None:
            problem = "no port"
        elif not 0 < port < 65536:
            problem = "port out of range"
        elif parts.path or parts.query or parts.fragment:
            problem = "unexpected path or query"
    if problem is not None:
        raise ArgumentError(
            f"make_executor: scheduler must be an address like 'tcp://HOST:PORT', "
            f"got {address!r} ({problem})"
        )


def make_executor(workers: int | None = None, scheduler: Any = None) -> Executor:
    """Build the executor for ``--workers N`` or ``--scheduler ADDRESS``.

    Parameters
    ----------
    workers : int, optional
        Number of local processes: ``None`` → all available cores, ``1`` →
        serial in this process (no pool), ``> 1`` → a process pool (forked or spawned:
        see the module Notes).
    scheduler : str or distributed.Client or distributed.LocalCluster, optional
        A Dask scheduler address ``"tcp://HOST:PORT"`` (a client is created and
        closed with the executor), an existing client (left open on close), or a
        cluster object such as ``LocalCluster`` (a client is created for it;
        the cluster is left running).

    Returns
    -------
    Executor
        :class:`SerialExecutor`, :class:`ProcessExecutor` or :class:`DaskExecutor`.

    Raises
    ------
    codesign.errors.ArgumentError
        ``workers`` is not an integer ≥ 1, both ``workers`` and ``scheduler`` are
        given, the address is malformed, or ``scheduler`` is of another type.
    ImportError
        A scheduler is given but ``dask[distributed]`` is not installed.
    """
    if workers is not None and scheduler is not None:
        raise ArgumentError(
            f"make_executor: give workers or scheduler, not both; got workers={workers!r}, "
            f"scheduler={scheduler!r}"
        )
    if scheduler is not None:
        return _dask_executor(scheduler)
    if workers is None:
        workers = available_cores()
    if isinstance(workers, bool) or not isinstance(workers, numbers.Integral):
        raise ArgumentError(f"make_executor: workers must be an integer >= 1, got {workers!r}")
    if workers < 1:
        raise ArgumentError(f"make_executor: workers must be >= 1, got {workers!r}")
    return SerialExecutor() if workers == 1 else ProcessExecutor(int(workers))


def _dask_executor(scheduler: Any) -> DaskExecutor:
    if isinstance(scheduler, str):
        _check_address(scheduler)
    try:
        import distributed
        from distributed.deploy.cluster import Cluster
    except ImportError as exc:
        if not isinstance(scheduler, str):
            raise ArgumentError(
                f"make_executor: scheduler must be an address string, got {scheduler!r}"
            ) from exc
        raise ArgumentError(
            "make_executor: a Dask scheduler needs dask[distributed] "
            "(pip install 'codesign[distributed]')"
        ) from exc
    if isinstance(scheduler, str | Cluster):
        return DaskExecutor(distributed.Client(scheduler), owns_client=True)
    if isinstance(scheduler, distributed.Client):
        return DaskExecutor(scheduler, owns_client=False)
    raise ArgumentError(
        "make_executor: scheduler must be an address 'tcp://HOST:PORT', a "
        f"distributed.Client or a Dask cluster, got {type(scheduler).__name__}"
    )
