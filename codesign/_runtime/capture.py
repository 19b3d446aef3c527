"""Capture of what solvers print (private): one helper for every caller.

CasADi sends IPOPT's messages and its warnings (e.g. "NLP is overconstrained")
to Python's ``sys.stdout``/``sys.stderr``; other native code writes to the file
descriptors 1 and 2 directly. :func:`captured` collects the first, and with
``descriptors=True`` the second, so that they reach a results file's log (or
nowhere) instead of the terminal.

Import convention::

    from codesign._runtime.capture import captured

    with captured() as out:
        solve()
    log(out.text)
"""

from __future__ import annotations

import contextlib
import io
import os
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass, field

__all__ = ["Captured", "captured"]


@dataclass
class Captured:
    """What was printed inside a :func:`captured` block (filled when the block ends).

    Attributes
    ----------
    chunks : list of str
        The captured text: what reached the file descriptors first (with
        ``descriptors=True``), then what reached Python's streams.
    """

    chunks: list[str] = field(default_factory=list)

    @property
    def text(self) -> str:
        """Everything captured, as one string."""
        return "".join(self.chunks)

    @property
    def lines(self) -> list[str]:
        """Everything captured, line by line (each chunk split on its own)."""
        return [line for chunk in self.chunks for line in chunk.splitlines()]


@contextlib.contextmanager
def captured(descriptors: bool = False) -> Iterator[Captured]:
    """Capture ``sys.stdout`` and ``sys.stderr`` (and the descriptors 1 and 2) in a block.

    Parameters
    ----------
    descriptors : bool
        Also redirect the C file descriptors 1 and 2 (to a temporary file), for
        native code that writes there directly.

    Yields
    ------
    Captured
        Filled with the captured text when the block ends, also on an exception.
    """
    out = Captured()
    text = io.StringIO()
    if not descriptors:
        try:
            with contextlib.redirect_stdout(text), contextlib.redirect_stderr(text):
                yield out
        finally:
            out.chunks.append(text.getvalue())
        return
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        try:
            saved = [os.dup(1), os.dup(2)]
        except OSError:  # no file descriptors to redirect
            saved = []
        try:
            with contextlib.redirect_stdout(text), contextlib.redirect_stderr(text):
                for fd in (1, 2)[: len(saved)]:
                    os.dup2(tmp.fileno(), fd)
                yield out
        finally:
            for fd, old in zip((1, 2), saved, strict=False):
                os.dup2(old, fd)
                os.close(old)
            tmp.seek(0)
            out.chunks.append(tmp.read().decode(errors="replace"))
            out.chunks.append(text.getvalue())
