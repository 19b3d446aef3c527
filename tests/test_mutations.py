"""Tests that the mutation check still mutates: its patterns match the source they target.

``python -m benchmarks mutations`` (minutes, not part of ``make test``) applies the
physics mutations of ``benchmarks/mutations.toml`` as exact textual substitutions
and reports a pattern that no longer occurs as an error. These tests read the same
file (directly, without importing ``benchmarks``) so that moving code breaks
``make test`` at once instead of silently disabling a mutation until the slow
check runs next.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
MUTATIONS_FILE = ROOT / "benchmarks" / "mutations.toml"
MUTATIONS = tomllib.loads(MUTATIONS_FILE.read_text())["mutations"]
EDITS = [
    pytest.param(edit, id=f"{m['name']}/{k}")
    for m in MUTATIONS
    for k, edit in enumerate(m["edits"])
]


def test_mutation_list_is_non_empty_and_names_are_unique():
    names = [m["name"] for m in MUTATIONS]
    assert len(names) >= 10
    assert len(set(names)) == len(names)
    assert all(m["edits"] for m in MUTATIONS)


@pytest.mark.parametrize("edit", EDITS)
def test_every_mutation_pattern_matches_its_target_source(edit):
    assert set(edit) == {"path", "old", "new", "count"}
    source = ROOT / edit["path"]
    assert source.is_file(), f"{edit['path']} does not exist"
    assert isinstance(edit["count"], int) and edit["count"] >= 1
    found = source.read_text().count(edit["old"])
    assert found == edit["count"], (
        f"{edit['path']}: {edit['old']!r} occurs {found}x, the mutation expects "
        f"{edit['count']}x (the source moved on: update benchmarks/mutations.toml)"
    )


@pytest.mark.parametrize("edit", EDITS)
def test_every_mutation_edit_changes_the_source(edit):
    assert edit["old"] and edit["new"] != edit["old"]


def test_test_files_named_to_catch_a_mutation_exist():
    named = [f for m in MUTATIONS for f in m.get("caught_by", [])]
    assert named  # at least "decay rate from sym(Kp)" names tests/test_stability.py
    for f in named:
        assert f.startswith("tests/test_") and (ROOT / f).is_file(), f
