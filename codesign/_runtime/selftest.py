"""Self-test work units of :mod:`codesign.parallel` and :mod:`codesign._runtime.malloc` (tests and
benchmarks use them).

They live in the package, not in a test module, so that any worker that can
import codesign can run them: spawned pool workers, ``LocalCluster`` workers
and remote Dask workers alike, whatever pytest's import mode. They also
smoke-test a real cluster::

    from codesign._runtime import selftest as _selftest
    from codesign.parallel import make_executor

    with make_executor(scheduler="tcp://HOST:8786") as executor:
        executor.map_units(_selftest.unit, [0.5], setup=_selftest.setup, setup_args=(1e-10,))
"""

from __future__ import annotations

import ctypes
import os
import time
from dataclasses import dataclass
from typing import Any

from codesign.errors import ArgumentError

__all__ = ["Result", "State", "mapped", "setup", "sleep", "unit"]

_BUILDS: dict[tuple, int] = {}


@dataclass(frozen=True)
class State:
    """What :func:`setup` builds once per process."""

    setup_args: tuple
    pid: int
    build: int  # how many times setup ran for these args in this process, this one included
    solver: Any  # casadi.Function (nlpsol, IPOPT)


@dataclass(frozen=True)
class Result:
    """One solve of min_x (x − p)² + x⁴ [-]."""

    p: float
    x: float
    f: float
    success: bool
    pid: int
    builds: int  # setup runs for these args in this process when the unit ran
    built_in: int  # pid of the process that built the state (the parent's, if forked after)


def setup(tol: float) -> State:
    """Build the IPOPT solver of min_x (x − p)² + x⁴ with parameter p; count the builds."""
    import casadi as ca

    if not tol > 0.0:
        raise ArgumentError(f"_selftest.setup: tol must be > 0, got {tol!r}")
    x = ca.SX.sym("x")
    p = ca.SX.sym("p")
    solver = ca.nlpsol(
        "selftest_solver",
        "ipopt",
        {"x": x, "p": p, "f": (x - p) ** 2 + x**4},
        {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False, "ipopt.tol": tol},
    )
    args = (tol,)
    _BUILDS[args] = _BUILDS.get(args, 0) + 1
    return State(args, os.getpid(), _BUILDS[args], solver)


def unit(state: State, p: float) -> Result:
    """Solve the self-test problem for parameter ``p`` with the cached solver."""
    p = float(p)
    if p != p or p in (float("inf"), float("-inf")):
        raise ArgumentError(f"_selftest.unit: p must be finite, got {p!r}")
    sol = state.solver(x0=0.0, p=p)
    return Result(
        p=p,
        x=float(sol["x"]),
        f=float(sol["f"]),
        success=bool(state.solver.stats()["success"]),
        pid=os.getpid(),
        builds=_BUILDS[state.setup_args],
        built_in=state.pid,
    )


def sleep(state: Any, seconds: float) -> tuple[float, int]:
    """Sleep ``seconds`` [s] and return ``(seconds, pid)``: makes completion order differ."""
    time.sleep(seconds)
    return seconds, os.getpid()


class _MallInfo2(ctypes.Structure):
    """glibc's ``struct mallinfo2`` (glibc >= 2.33)."""

    _fields_ = [(name, ctypes.c_size_t) for name in ("arena", "ordblks", "smblks", "hblks",
                "hblkhd", "usmblks", "fsmblks", "uordblks", "fordblks", "keepcost")]  # fmt: skip


def _mapped_bytes() -> int:
    """Bytes glibc's malloc holds in ``mmap``-ed blocks now (``mallinfo2().hblkhd``)."""
    mallinfo2 = ctypes.CDLL(None).mallinfo2
    mallinfo2.restype = _MallInfo2
    return int(mallinfo2().hblkhd)


def mapped(state: Any, megabytes: int) -> tuple[bool, int]:
    """Whether a ``megabytes`` [MiB] array allocated now is ``mmap``-ed; and the pid.

    Allocates and frees the array twice and reports the second allocation, as a
    solve's work arrays are allocated again in every solve: a process that keeps
    freed work arrays on its heap (:mod:`codesign._runtime.malloc`, or glibc's default
    dynamic threshold once it has grown) returns False, one started with Dask's
    ``MALLOC_TRIM_THRESHOLD_`` True. Needs glibc >= 2.33 (``mallinfo2``).
    """
    import numpy as np

    n = int(megabytes) << 17  # float64 elements
    np.ones(n)  # the first allocation (and free) of this size
    before = _mapped_bytes()
    array = np.ones(n)
    grown = _mapped_bytes() - before
    del array
    return grown >= n * 8, os.getpid()
