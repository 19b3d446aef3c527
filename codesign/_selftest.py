"""Self-test work units of :mod:`codesign.parallel` (tests and benchmarks use them).

They live in the package, not in a test module, so that any worker that can
import codesign can run them: spawned pool workers, ``LocalCluster`` workers
and remote Dask workers alike, whatever pytest's import mode. They also
smoke-test a real cluster::

    from codesign import _selftest
    from codesign.parallel import make_executor

    with make_executor(scheduler="tcp://HOST:8786") as executor:
        executor.map_units(_selftest.unit, [0.5], setup=_selftest.setup, setup_args=(1e-10,))
"""

from __future__ import annotations

import os
import resource
import time
from dataclasses import dataclass
from typing import Any

from codesign.errors import ArgumentError

__all__ = ["Result", "State", "page_faults", "setup", "sleep", "unit"]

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


def page_faults(state: Any, megabytes: int) -> tuple[int, int]:
    """Allocate and free a ``megabytes`` [MiB] array 50 times; return (minor page faults, pid).

    A process that keeps freed work arrays on its heap (:mod:`codesign._malloc`)
    faults almost never after the first allocation; one that maps and unmaps
    them faults on its pages every time (about 500 per 4 MiB array).
    """
    import numpy as np

    n = int(megabytes) << 17  # float64 elements
    np.ones(n)  # the first allocation may fault
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    for _ in range(50):
        np.ones(n)
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before, os.getpid()
