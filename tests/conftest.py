"""Fixtures shared by several test modules (problem factories live in ``problems.py``)."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from problems import whole_arm_ellipse

LONGEST_FIRST = (
    "tests/test_synthesis.py",
    "study_family_parallel_jaw",
    "study_fruit_parallel_jaw",
    "synthesis_starts",
    "tests/test_synthesis_policy.py",
    "tests/test_crash.py",
    "tests/test_planning.py",
    "study_two_finger_trapezoid",
    "tests/test_app_run.py",
    "crash_sweep_rare",
    "crash_sweep_eager",
    "tests/test_synthesis_serve.py",
    "crash_tiny_study",
    "tests/test_maps.py",
    "study_whole_arm_ellipse",
    "tests/test_hostile.py",
    "study_table1_three_finger",
    "tests/test_app_report.py",
    "tests/test_wheel.py",
)
"""The longest ``xdist_group`` s of the suite, longest first (measured with ``pytest
--durations=0``): handed to the workers before the rest, so that no long group starts
last and runs alone at the end (``make test`` passes ``--no-loadscope-reorder``: xdist's
own order, most tests first, would hand the long one-test groups out last)."""


def _group(item) -> str:
    marker = item.get_closest_marker("xdist_group")
    return str(marker.args[0] if marker.args else marker.kwargs.get("name", ""))


def pytest_collection_modifyitems(config, items):
    """Under ``--dist loadgroup`` a test file stays on one worker (as ``--dist loadfile``:
    its module fixtures are built once) unless its tests name their own ``xdist_group``
    (how ``make test`` splits the long files across the two workers); the groups of
    :data:`LONGEST_FIRST` go first, each test's order otherwise kept. A test that
    loads pages in Chromium (the ``browser`` fixture) is marked ``slow``."""
    for item in items:
        if "browser" in getattr(item, "fixturenames", ()):  # Chromium: seconds a page
            item.add_marker(pytest.mark.slow)
        if item.get_closest_marker("xdist_group") is None:
            item.add_marker(pytest.mark.xdist_group(item.nodeid.split("::", 1)[0]))
    rank = {name: i for i, name in enumerate(LONGEST_FIRST)}
    order = {id(item): i for i, item in enumerate(items)}
    items.sort(key=lambda it: (rank.get(_group(it), len(rank)), order[id(it)]))


TINY = Path(__file__).parent / "data" / "tiny_fixture.toml"
"""The tiny study (about 5 s): one design, two dimension cells."""

# the dimension cell of the whole-arm paper's design (see tests/test_seed000.py):
# link1_length, link2_length, pad1_along, pad2_along, base_x, base_y [m]
WHOLE_ARM_CELL_LO = np.array([0.45, 0.45, 0.0, 0.0, 0.0, 0.0])
WHOLE_ARM_CELL_HI = np.array([0.80, 0.80, 0.45, 0.45, 0.0, 0.0])


@pytest.fixture(scope="session")
def whole_arm_design():
    """The whole-arm paper's ellipse grasp designed by the co-design NLP (criterion mode, ω0 = 900
    rad/s).

    Returns ``(model, problem, combination, result)``; solved once per session.
    """
    from codesign.nlp import NLPOptions, build_nlp

    model, problem, comb = whole_arm_ellipse()
    nlp = build_nlp(problem, NLPOptions(stability="criterion", omega0=900.0))
    result = nlp.solve(comb, WHOLE_ARM_CELL_LO, WHOLE_ARM_CELL_HI)
    assert result.success, result.message
    return model, problem, comb, result


@pytest.fixture(scope="session")
def tiny_results_file(tmp_path_factory) -> Path:
    """The tiny study run once per test process (``codesign run``, serial, quiet).

    Shared by every module that reads a small complete results file: treat it as
    read-only and take a copy (:func:`tiny_results_copy`) to change it.
    """
    from codesign.cli import main

    path = tmp_path_factory.mktemp("tiny-session") / "tiny.h5"
    assert main(["run", str(TINY), "--workers", "1", "--quiet", "--output", str(path)]) == 0
    return path


def tiny_results_copy(tiny_results_file: Path, folder: Path) -> Path:
    """A copy of the shared tiny results file in ``folder``, free to change."""
    path = Path(folder) / "tiny.h5"
    shutil.copy(tiny_results_file, path)
    return path


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    """Headless Chromium (the system package) for the pages the report and docs tests load;
    the tests are skipped where it is not installed."""
    from test_app_report import CHROMIUM, Browser

    if CHROMIUM is None:
        pytest.skip("chromium is not installed (the system package; .ci/run installs it)")
    b = Browser(CHROMIUM, tmp_path_factory.mktemp("chromium") / "profile")
    yield b
    b.close()
