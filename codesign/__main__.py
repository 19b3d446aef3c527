"""``python -m codesign``: the command line of :mod:`codesign.cli`.

Import convention::

    import codesign as cds
"""

from __future__ import annotations

from codesign.cli import main

__all__: list[str] = []

if __name__ == "__main__":
    raise SystemExit(main())
