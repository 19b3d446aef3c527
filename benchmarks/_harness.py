"""``tests/harness.py`` for the benchmarks, loaded from its file (the tests never import a
benchmark, and ``tests/`` is not a package).

Import convention::

    from benchmarks._harness import harness

    H = harness()
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

NAME = "codesign_tests_harness"
PATH = Path(__file__).resolve().parents[1] / "tests" / "harness.py"


def harness():
    """The module ``tests/harness.py`` (loaded once per process)."""
    if NAME not in sys.modules:
        spec = importlib.util.spec_from_file_location(NAME, PATH)
        module = importlib.util.module_from_spec(spec)
        sys.modules[NAME] = module
        spec.loader.exec_module(module)
    return sys.modules[NAME]
