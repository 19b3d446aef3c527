"""The terminal's warning channel: every warning as one line ``codesign <verb>: warning: ...``.

Three kinds of warnings reach a user: Python warnings (a numpy ``RuntimeWarning``,
:class:`codesign.objects.ExcludedSamplesWarning`, an incomplete results file),
CasADi's warnings, which it prints through Python's streams as
``CasADi - <date> <time> WARNING("...") [file:line]`` (e.g. "NLP is
overconstrained"), and the CLI's own. :func:`warning_channel` turns the first two
into calls of one function ``warn(message)`` — the CLI's one-line printer — each
distinct message once; everything else printed passes through unchanged.
:func:`casadi_warnings` finds CasADi's warnings in captured text (a run's
``/log``), so a run that keeps the solvers' output in its file still shows them.

Import convention::

    from codesign.app.terminal import warning_channel

    with warning_channel(print):
        ...
"""

from __future__ import annotations

import contextlib
import io
import re
import sys
import warnings
from collections.abc import Callable, Iterator

__all__ = ["CasadiWarning", "casadi_warnings", "warning_channel"]

_CASADI = re.compile(r"CasADi - \S+ \S+ WARNING\(\"(?P<message>.*)\"\)(?: \[(?P<where>[^\]]*)\])?")


class CasadiWarning(UserWarning):
    """A warning CasADi printed (found in captured output, re-issued as a Python warning)."""


def casadi_warnings(text: str) -> list[str]:
    """The messages of CasADi's warnings in ``text``, in order, each once.

    Parameters
    ----------
    text : str
        Captured output of the solvers.

    Returns
    -------
    list of str
        E.g. ``["NLP is overconstrained: There are 7 equality constraints but only 6
        variables."]``.
    """
    seen: dict[str, None] = {}
    for match in _CASADI.finditer(text):
        seen.setdefault(match.group("message"), None)
    return list(seen)


class _Lines(io.TextIOBase):
    """A text stream that passes lines to ``target`` but CasADi's warnings to ``warn``."""

    def __init__(self, target, warn: Callable[[str], None]):
        self.target, self.warn, self.pending = target, warn, ""

    def writable(self) -> bool:
        return True

    def write(self, text: str) -> int:
        self.pending += text
        while "\n" in self.pending:
            line, self.pending = self.pending.split("\n", 1)
            self._line(line + "\n")
        if self.pending and not self.pending.startswith("CasADi - "[: len(self.pending)]):
            self.target.write(self.pending)  # progress bars redraw without a newline
            self.pending = ""
        return len(text)

    def _line(self, line: str) -> None:
        match = _CASADI.search(line)
        if match:
            self.warn(f"CasADi: {match.group('message')}")
        else:
            self.target.write(line)

    def flush(self) -> None:
        if self.pending and not _CASADI.search(self.pending):
            self.target.write(self.pending)
            self.pending = ""
        with contextlib.suppress(AttributeError, ValueError, OSError):
            self.target.flush()

    def isatty(self) -> bool:
        return bool(getattr(self.target, "isatty", lambda: False)())

    @property
    def encoding(self):  # type: ignore[override]
        return getattr(self.target, "encoding", "utf-8")

    @property
    def errors(self):  # type: ignore[override]
        return getattr(self.target, "errors", "strict")

    def __getattr__(self, name: str):  # buffer and the like: the target's
        return getattr(self.target, name)

    def fileno(self) -> int:
        return self.target.fileno()


@contextlib.contextmanager
def warning_channel(warn: Callable[[str], None]) -> Iterator[None]:
    """Send every Python and CasADi warning to ``warn`` as one message, each distinct one once.

    Parameters
    ----------
    warn : callable
        ``warn(message)``: prints one line (the CLI's ``codesign <verb>: warning: ...``).
    """
    seen: set[str] = set()

    def once(message: str) -> None:
        text = " ".join(str(message).split())
        if text not in seen:
            seen.add(text)
            warn(text)

    def show(message, category, filename, lineno, file=None, line=None) -> None:
        # codesign's own warnings (UserWarning subclasses) say what they are; numpy's
        # RuntimeWarning and the like are named
        kind = "" if issubclass(category, UserWarning) else f"{category.__name__}: "
        once(f"{kind}{message}")

    out, err = _Lines(sys.stdout, once), _Lines(sys.stderr, once)
    with warnings.catch_warnings():
        warnings.showwarning = show
        try:
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                yield
        finally:
            out.flush()
            err.flush()
