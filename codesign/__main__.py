"""``python -m codesign``: the command line of :mod:`codesign.cli`.

The signal handlers of :mod:`codesign._signals` come first, before the command
line's own imports, so a Ctrl-C at any point after the interpreter's start-up is
a clean stop (:func:`codesign.cli.main` keeps using them).

Import convention::

    import codesign as cds
"""

from __future__ import annotations

__all__: list[str] = []

if __name__ == "__main__":
    from codesign._signals import StopOnSignals

    with StopOnSignals():
        from codesign.cli import main

        code = main()
    raise SystemExit(code)
