"""glibc malloc thresholds for the processes that run a study's solves.

IPOPT, MUMPS and CasADi allocate and free work arrays of a few hundred kB to a
few MB in every solve. glibc's default serves those with ``mmap`` and gives them
back to the system when they are freed, until its dynamic threshold has grown
past them; a process started with ``MALLOC_TRIM_THRESHOLD_`` set (Dask's nanny
sets it to 64 kiB in every worker, ``distributed.nanny.pre-spawn-environ``) loses
that dynamic threshold, so every such array is mapped and unmapped again and the
heap is trimmed at almost every ``free``. Measured on the demo study, serial, in
alternating runs: 17.4–19.0 s wall with Dask's setting against 13.6–14.6 s
with glibc's default and 13.1 s with the thresholds below.

:func:`tune` sets the thresholds of this process once: arrays up to
:data:`MMAP_THRESHOLD` come from the heap, and up to :data:`TRIM_THRESHOLD` of
free heap is kept for the next solve instead of being returned. Every executor
calls it before the first work unit of a process (:mod:`codesign.parallel`). It
does nothing where the C library has no ``mallopt`` (not glibc) or when the
environment sets ``CODESIGN_TUNE_MALLOC=0``.
"""

from __future__ import annotations

import ctypes
import os
import sys

__all__ = ["MMAP_THRESHOLD", "TRIM_THRESHOLD", "tune"]

MMAP_THRESHOLD = 32 << 20
"""Allocations smaller than this come from the heap, not ``mmap`` [bytes]
(glibc's largest dynamic threshold on 64-bit systems)."""

TRIM_THRESHOLD = 64 << 20
"""Free heap above this is returned to the system [bytes] (twice
:data:`MMAP_THRESHOLD`, as glibc's dynamic rule keeps it)."""

ENVIRONMENT_SWITCH = "CODESIGN_TUNE_MALLOC"
"""Environment variable that turns :func:`tune` off when set to ``0``."""

_M_TRIM_THRESHOLD = -1  # <malloc.h>
_M_MMAP_THRESHOLD = -3

_state: dict = {"pid": None, "tuned": False}


def tune() -> bool:
    """Set this process's malloc thresholds for IPOPT's work arrays (once per process).

    Returns
    -------
    bool
        True if the thresholds are set (now or by an earlier call in this
        process); False off Linux, where ``mallopt`` is missing or refuses them
        (not glibc), or with ``CODESIGN_TUNE_MALLOC=0``.
    """
    if _state["pid"] == os.getpid():
        return _state["tuned"]
    _state["pid"] = os.getpid()  # a forked child sets them again (inherited; harmless)
    _state["tuned"] = False
    switched_off = os.environ.get(ENVIRONMENT_SWITCH, "").strip() == "0"
    if switched_off or not sys.platform.startswith("linux"):
        return False
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):  # pragma: no cover - no C library mallopt (not glibc)
        return False
    mallopt.argtypes = (ctypes.c_int, ctypes.c_int)
    mallopt.restype = ctypes.c_int
    # either call ends glibc's dynamic thresholds, so both are set
    _state["tuned"] = bool(mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD)) and bool(
        mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD)
    )
    return _state["tuned"]
