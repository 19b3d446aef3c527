"""Terminal-safe text (private; :func:`printable` is re-exported by :mod:`codesign.app.show`).

Its own module so that the modules printing stored strings (``show``, ``stored``,
the command line) import it without importing each other.

Import convention::

    from codesign.app._text import printable
"""

from __future__ import annotations

__all__ = ["MAX_SHOWN", "printable"]


MAX_SHOWN = 1000
"""Longest string (or line) :func:`printable` shows [characters]; longer ones are cut."""


def printable(text: object, limit: int | None = MAX_SHOWN) -> str:
    """``text`` with every non-printable character escaped, safe to print to a terminal.

    Control characters (ESC of ANSI sequences, CR, LF, BEL, backspace, the C1
    controls), format characters (bidirectional overrides, zero-width marks) and
    line separators become ``\\xNN``/``\\uNNNN`` escapes, so a string read from
    a file can neither move the cursor, recolour the terminal nor forge lines.
    Everything :meth:`str.isprintable` accepts (letters, ``·``, ``³``, ``α``, the
    space) is kept.

    Parameters
    ----------
    text : object
        Converted with :class:`str` first.
    limit : int or None, optional
        Show at most this many characters (default :data:`MAX_SHOWN`); a longer
        text is cut and ends in ``... [N more characters]``. None: no limit.

    Returns
    -------
    str
        One line.
    """
    s = str(text)
    more = 0
    if limit is not None and len(s) > limit:
        s, more = s[:limit], len(s) - limit
    if not s.isprintable():
        s = "".join(c if c.isprintable() else _escaped(c) for c in s)
    return s + (f"... [{more} more characters]" if more else "")


def _escaped(c: str) -> str:
    code = ord(c)
    if code < 0x100:
        return f"\\x{code:02x}"
    return f"\\u{code:04x}" if code < 0x10000 else f"\\U{code:08x}"
