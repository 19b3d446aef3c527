"""``python -m codesign``: the command line of :mod:`codesign.cli`.

The signal handlers of :mod:`codesign._runtime.signals` come first, before the command
line's own imports, and stay until the process exits: a SIGINT or SIGTERM at any
point after the interpreter's own start-up is a clean stop
(:func:`codesign.cli.main` uses them, gives the read verbs the default handlers
back, and ignores a signal that comes after the command's last safe point, as the
process exits: its work is done).

Import convention::

    import codesign as cds
"""

from __future__ import annotations

__all__: list[str] = []

if __name__ == "__main__":
    from codesign._runtime.signals import StopOnSignals

    StopOnSignals().__enter__()  # never left: main keeps it until the process exits
    from codesign.cli import main

    raise SystemExit(main())
