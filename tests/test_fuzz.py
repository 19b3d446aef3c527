"""Property-based fuzzing of the study loader and the results reader (seeded, bounded).

Every generated study (hostile edits of a shipped one, :func:`fuzzing.mutated_study`)
and every generated results file (hostile edits of a run's file,
:func:`fuzzing.mutate_results`) ends with exit 0, 1 or 2, one line per message on
the CLI's channel, never exit 3 and never a traceback. Hypothesis draws the seeds
(``derandomize=True``: the same cases on every run); ``python -m benchmarks fuzz``
runs the same generators on many more cases.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from fuzzing import mutate_results, mutated_study, outcome
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from codesign.cli import EXIT_OK, main

ROOT = Path(__file__).resolve().parents[1]
TINY = ROOT / "tests" / "data" / "tiny_fixture.toml"
BASES = [TINY, ROOT / "studies" / "plan_parallel_jaw.toml"]

FUZZ = settings(derandomize=True, deadline=None, database=None, max_examples=40,
                suppress_health_check=[HealthCheck.function_scoped_fixture,
                                       HealthCheck.too_slow])  # fmt: skip
"""Seeded (the same cases each run) and bounded: 40 cases a test, a few seconds each."""


@FUZZ
@given(rng=st.randoms(use_true_random=False), base=st.sampled_from(BASES))
def test_every_generated_study_is_checked_in_lines_never_exit_3(rng, base, tmp_path_factory):
    folder = tmp_path_factory.mktemp("study")
    path = folder / "study.toml"
    text = mutated_study(base.read_text(encoding="utf-8"), rng)
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    seen = outcome(["check", str(path)])
    assert not seen.problems, (seen.problems, text[:2000], seen.err[:2000])


@pytest.fixture(scope="module")
def run_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("fuzz") / "tiny.h5"
    assert main(["run", str(TINY), "--workers", "1", "--quiet", "--output", str(path)]) == EXIT_OK
    return path


@pytest.mark.slow
@FUZZ
@given(
    rng=st.randoms(use_true_random=False),
    verb=st.sampled_from([["show"], ["show", "--design", "design0"], ["export", "--csv"]]),
)
def test_every_generated_results_file_is_read_in_lines_never_exit_3(rng, verb, run_file,
                                                                   tmp_path_factory):  # fmt: skip
    folder = tmp_path_factory.mktemp("file")
    path = folder / "bad.h5"
    shutil.copy(run_file, path)
    mutate_results(path, rng)
    argv = [verb[0], str(path), *verb[1:]] + ([str(folder / "csv")] if verb[0] == "export" else [])
    seen = outcome(argv)
    assert not seen.problems, (seen.problems, seen.err[:2000])
