"""SIGINT and SIGTERM as a stop at the next safe point, from the command line's entry on.

The ``codesign`` command line installs :class:`StopOnSignals` first thing in
:func:`codesign.cli.main`, before it imports the library or reads a study, and
keeps it for the verbs that write files (``run``, ``plan``, ``map``); the other
verbs get the default handlers back. :func:`codesign.app.run_study` and
:func:`codesign.app.plan_study` use the installed one (:func:`stopping`) or, called
from Python, install their own for the run.

The first signal only records a stop request (:func:`codesign._runtime.interrupt.request`,
polled by IPOPT's iteration callback, and :meth:`StopOnSignals.check`, called at
the safe points of the verbs): a handler never raises, since it also runs inside
CasADi's interrupt check, where an exception would end a solve early and be
stored as its result. :meth:`StopOnSignals.check` raises
:class:`~codesign.errors.RunInterrupted` (the CLI prints one line and exits 128 +
the signal's number). A second signal stops the process at once with one line
(``os._exit``); what is on disk is then what a kill leaves (crash-safe files).
This module imports nothing heavy, so it is in place before the imports that take
the start-up's time (``python -m codesign`` installs it before it imports the
command line). After the command's last check, :func:`codesign.cli.main` holds
the signals (blocked, recorded) until the process's last exit hook
(:func:`until_exit`, :func:`exit_at_last`), which reports one that came — one
line, exit 128 + signal — and ends the process with ``os._exit``. Two windows
remain, both outside codesign's code and both safe for the files: a signal
during the interpreter's own start-up (before any codesign code runs) has its
default effect, and one after that last hook (the kernel tearing the process
down) is lost with the process, whose work is done.

Import convention::

    from codesign._runtime.signals import StopOnSignals, stopping
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
from collections.abc import Iterator

from codesign._runtime import interrupt as _interrupt
from codesign.errors import RunInterrupted

__all__ = ["StopOnSignals", "active", "exit_at_last", "stopping", "until_exit"]

_installed: list[StopOnSignals] = []


class StopOnSignals:
    """Turn SIGINT and SIGTERM into a stop request (a context manager; see the module notes).

    Entering installs the handlers (in the main thread only, where Python runs
    signal handlers) and clears any earlier stop request; exiting restores the
    previous handlers.

    Parameters
    ----------
    verb : str
        Who stops, for the messages (``"run"`` gives ``codesign run: ...``).
    hint : str
        What the stop leaves behind, appended to the messages (e.g. ``"x.h5 is
        resumable with --resume"``); settable later as the attribute ``hint``.
    """

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self, verb: str = "codesign", hint: str = ""):
        self.verb = verb
        self.hint = hint
        self._previous: dict = {}

    def __enter__(self) -> StopOnSignals:
        if threading.current_thread() is threading.main_thread():
            _interrupt.clear()  # a new run starts clean
            for signum in self.SIGNALS:
                self._previous[signum] = signal.signal(signum, self._handle)
            _installed.append(self)
        return self

    def __exit__(self, *exc_info) -> None:
        self.uninstall()

    def uninstall(self) -> None:
        """Restore the previous handlers (idempotent); a stop request stays recorded."""
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)
        self._previous = {}
        if self in _installed:
            _installed.remove(self)

    def _handle(self, signum: int, _frame) -> None:
        if not _interrupt.requested():
            _interrupt.request(signum)
            return
        where = f"; {self.hint}" if self.hint else ""
        os.write(2, f"codesign {self.verb}: {signal.Signals(signum).name} again, stopping at "
                    f"once{where}\n".encode())  # fmt: skip
        os._exit(128 + signum)

    @property
    def signum(self) -> int | None:
        """The signal of the stop request, or None."""
        return _interrupt.signal_number()

    def check(self) -> None:
        """Raise :class:`~codesign.errors.RunInterrupted` if a stop was requested."""
        signum = _interrupt.signal_number()
        if signum is not None:
            where = f"; {self.hint}" if self.hint else ""
            raise RunInterrupted(f"stopped on {signal.Signals(signum).name}{where}", signum)


def active() -> StopOnSignals | None:
    """The handler installed last and still in place, or None."""
    return _installed[-1] if _installed else None


@contextlib.contextmanager
def stopping(verb: str, hint: str = "") -> Iterator[StopOnSignals]:
    """The installed :class:`StopOnSignals` (its messages set to ``verb``, ``hint``), or a new one.

    A request recorded before (e.g. while the study was loading) is kept when
    the handler is already installed, so the verb's first :meth:`~StopOnSignals.check`
    stops it.
    """
    current = active()
    if current is not None:
        before = (current.verb, current.hint)
        current.verb, current.hint = verb, hint
        try:
            yield current
        finally:
            current.verb, current.hint = before
        return
    with StopOnSignals(verb, hint) as stop:
        yield stop


# ---- the process's end: a signal after the command's last check still gets its line ----

_ending: dict = {}


def until_exit() -> None:
    """Register :func:`_last` as the process's last exit hook (call first thing in main).

    Registered before the verbs import anything, it runs after every other exit hook
    (they run in reverse order of registration).
    """
    if not _ending.get("registered"):
        import atexit

        atexit.register(_last)
        _ending["registered"] = True


def exit_at_last(code: int) -> None:
    """Record the command's exit code and hold SIGINT and SIGTERM until the process ends.

    From here on the signals are blocked in the main thread (pending, not lost) and
    recorded if another thread takes them; :func:`_last`, the last exit hook, then
    reports one that came — one line, exit 128 + its number — and ends the process
    with ``os._exit`` (nothing of the interpreter's own finalization is left to
    interrupt). Without :func:`until_exit` before, the signals are only recorded.
    """
    _ending["code"] = int(code)
    for signum in StopOnSignals.SIGNALS:
        signal.signal(signum, _record)
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_BLOCK, StopOnSignals.SIGNALS)


def _record(signum: int, _frame) -> None:
    _ending.setdefault("late", signum)


def _last() -> None:
    if "code" not in _ending:
        return
    code = _ending["code"]
    late = _ending.get("late")
    if late is None and hasattr(signal, "sigpending"):
        pending = sorted(set(signal.sigpending()) & set(StopOnSignals.SIGNALS))
        late = pending[0] if pending else None
    import sys

    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    if late is not None and code != 128 + late:
        with contextlib.suppress(OSError):
            os.write(2, f"codesign: {signal.Signals(late).name} came as the command ended; its "
                        "work is done and what it wrote is complete\n".encode())  # fmt: skip
        code = 128 + late
    os._exit(code)
