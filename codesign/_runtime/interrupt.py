"""The process's stop request: how a signal reaches a solver's iteration loop.

A signal handler (the CLI's, or :func:`codesign.app.run_study`'s) calls
:func:`request`; IPOPT's intermediate callback (``codesign.nlp``) polls
:func:`requested` every iteration and ends the solve with
``User_Requested_Stop``, and a work unit that sees such a stop raises
:class:`~codesign.errors.RunInterrupted` instead of storing a truncated
result. Only a flag is kept (a handler must never raise inside CasADi).
"""

from __future__ import annotations

__all__ = ["clear", "request", "requested", "signal_number"]

_state = {"signum": None}


def request(signum: int) -> None:
    """Ask the current work to stop at its next check (first request wins)."""
    if _state["signum"] is None:
        _state["signum"] = int(signum)


def requested() -> bool:
    """True once a stop was requested (until :func:`clear`)."""
    return _state["signum"] is not None


def signal_number() -> int | None:
    """The signal of the first request, or None."""
    return _state["signum"]


def clear() -> None:
    """Forget a request (a new run starts clean)."""
    _state["signum"] = None
