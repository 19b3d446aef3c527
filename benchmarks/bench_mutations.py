"""Mutation check of the physics tests: ``python -m benchmarks mutations``.

Each mutation is a plausible physics bug — a sign, a constant, an exponent, a
choice of point — written as exact textual substitutions in the package's
source. The list lives in ``benchmarks/mutations.toml`` (read here with
:mod:`tomllib`, and by ``tests/test_mutations.py``, which checks in ``make test``
that every substitution's text still occurs in its source as often as expected).
For every mutation the runner copies the package (``codesign/``,
``gripper_topologies/``, ``tests/``, ``studies/``, ``pyproject.toml``) to a
temporary directory, applies the substitutions there (never in the working
tree), and runs ``python -m pytest -q`` on each physics test file with that copy
as the working directory, so the copy is what ``import codesign`` finds
(``test_model``, ``test_seed000`` and ``test_reference`` run to the end, so every
test that catches the mutation is listed; the slower files stop at the first
failure, ``-x``).

A mutation is *caught* when it makes at least one test of ``tests/test_model.py``
or ``tests/test_seed000.py`` fail **and** at least one of the independent-reference
tests (``tests/test_reference.py``) — unless its entry names the test files that
must catch it (``caught_by``, e.g. ``tests/test_stability.py`` for a bug of
``decay_rate`` that no model test can see): then it is caught when every one of
those files fails. A ``caught_by`` file is run, to the end, for every mutation
and the baseline (one more column of the table). It prints one row per mutation
and returns 1 when a mutation escapes, when a substitution's text no longer
occurs in the source exactly as often as expected (the source moved on: update
the pattern), or when the unmutated copy does not pass (then nothing can be
concluded).

Two test processes at most run at a time.
"""

from __future__ import annotations

import concurrent.futures
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MUTATIONS_FILE = Path(__file__).with_name("mutations.toml")  # the list of mutations
COPIED = ("codesign", "gripper_topologies", "tests", "studies")
WORKERS = 2
TIMEOUT = 900  # [s] per test file; a hang counts as a failure and is reported as one

#: test files run per mutation, and the label printed for each
FILES = {
    "model": "tests/test_model.py",
    "seed000": "tests/test_seed000.py",
    "reference": "tests/test_reference.py",
    "physics": "tests/test_physics.py",
    "thresholds": "tests/test_app_thresholds.py",
}  # plus the ``caught_by`` files of the mutations (see :func:`files_to_run`)
MODEL_FILES = ("model", "seed000")  # one of these must catch it ...
REFERENCE_FILES = ("reference",)  # ... and one of these
COMPLETE = ("model", "seed000", "reference")  # run to the end: every catching test is listed


@dataclass(frozen=True)
class Mutation:
    """A named physics bug: ``(path, old, new, expected count)`` substitutions.

    ``caught_by`` names the test files that must all catch it (empty: the default
    rule, a model/seed000 file and a reference file).
    """

    name: str
    edits: tuple[tuple[str, str, str, int], ...]
    caught_by: tuple[str, ...] = ()


_MUTATION_KEYS = {"name", "edits", "caught_by"}
_EDIT_KEYS = {"path", "old", "new", "count"}


def load_mutations(path: Path = MUTATIONS_FILE) -> tuple[Mutation, ...]:
    """Read the mutations from a TOML file (``[[mutations]]`` with ``[[mutations.edits]]``).

    Parameters
    ----------
    path : pathlib.Path, optional
        The TOML file; default ``benchmarks/mutations.toml``.

    Returns
    -------
    tuple of Mutation
        In the order of the file.

    Raises
    ------
    ValueError
        If the file is not valid TOML, an entry lacks a key or has an unknown one,
        a value has the wrong type, a count is not a positive integer, an edit's
        ``new`` equals its ``old``, a ``caught_by`` file is not under ``tests/``,
        or two mutations share a name.
    """
    try:
        entries = tomllib.loads(Path(path).read_text()).get("mutations", [])
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path}: not valid TOML: {exc}") from exc
    if not isinstance(entries, list) or not entries:
        raise ValueError(f"{path}: expected a non-empty [[mutations]] array")
    mutations = []
    for k, entry in enumerate(entries):
        if not isinstance(entry, dict):
            raise ValueError(f"{path}: mutation {k} must be a table, got {entry!r}")
        where = f"{path}: mutation {k} ({entry.get('name', '?')!r})"
        keys = set(entry)
        if not {"name", "edits"} <= keys <= _MUTATION_KEYS:
            raise ValueError(f"{where}: keys must be name, edits[, caught_by], got {sorted(keys)}")
        name, raw_edits = entry["name"], entry["edits"]
        caught_by = entry.get("caught_by", [])
        if not isinstance(name, str) or not name:
            raise ValueError(f"{where}: name must be a non-empty string")
        if not isinstance(raw_edits, list) or not raw_edits:
            raise ValueError(f"{where}: needs at least one [[mutations.edits]]")
        if not isinstance(caught_by, list) or not all(
            isinstance(f, str) and f.startswith("tests/") and f.endswith(".py") for f in caught_by
        ):
            raise ValueError(f"{where}: caught_by must list test files tests/<name>.py")
        edits = []
        for e in raw_edits:
            if not isinstance(e, dict) or set(e) != _EDIT_KEYS:
                raise ValueError(f"{where}: an edit's keys must be {sorted(_EDIT_KEYS)}, "
                                 f"got {e!r}")  # fmt: skip
            if not all(isinstance(e[key], str) for key in ("path", "old", "new")):
                raise ValueError(f"{where}: path, old and new must be strings")
            if not isinstance(e["count"], int) or isinstance(e["count"], bool) or e["count"] < 1:
                raise ValueError(f"{where}: count must be a positive integer, got {e['count']!r}")
            if not e["old"] or e["new"] == e["old"]:
                raise ValueError(f"{where}: old must be non-empty and new must differ from it")
            edits.append((e["path"], e["old"], e["new"], e["count"]))
        mutations.append(Mutation(name, tuple(edits), tuple(caught_by)))
    names = [m.name for m in mutations]
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise ValueError(f"{path}: mutation names must be unique, repeated: {repeated}")
    return tuple(mutations)


def files_to_run(mutations) -> dict[str, str]:
    """:data:`FILES` plus every ``caught_by`` file of ``mutations``, by label.

    A file outside :data:`FILES` is labelled by its name without ``test_`` and
    ``.py`` (``tests/test_stability.py`` -> ``stability``).
    """
    files = dict(FILES)
    for m in mutations:
        for path in m.caught_by:
            if path not in files.values():
                files[Path(path).stem.removeprefix("test_")] = path
    return files


def _label(files: dict[str, str], path: str) -> str:
    return next(label for label, p in files.items() if p == path)


@dataclass
class Outcome:
    """The result of one test file on one copy."""

    failed: bool
    first: str  # the first failing test (or the error), "" when it passed
    seconds: float
    tests: tuple[str, ...] = ()  # every failing test (without parameters)


def make_copy(dest: Path) -> None:
    """Copy the package, its tests and studies to ``dest``."""
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", ".pytest_cache", "*.h5")
    for name in COPIED:
        shutil.copytree(ROOT / name, dest / name, ignore=ignore)
    shutil.copy2(ROOT / "pyproject.toml", dest / "pyproject.toml")


def apply(mutation: Mutation, dest: Path) -> str:
    """Apply the substitutions in ``dest``; return an error message ('' when all matched)."""
    errors = []
    for path, old, new, count in mutation.edits:
        file = dest / path
        if not file.is_file():
            errors.append(f"{path} does not exist")
            continue
        text = file.read_text()
        found = text.count(old)
        if found != count:
            errors.append(f"{path}: pattern {old!r} found {found}x, expected {count}x")
            continue
        file.write_text(text.replace(old, new))
    return "; ".join(errors)


def _env(dest: Path) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(dest)
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    env.setdefault("MPLBACKEND", "Agg")
    return env


def imports_copy(dest: Path) -> bool:
    """True when ``import codesign`` in ``dest`` finds the copy, not an installed package."""
    out = subprocess.run(
        [sys.executable, "-c", "import codesign; print(codesign.__file__)"],
        cwd=dest, env=_env(dest), capture_output=True, text=True, check=False,
    )  # fmt: skip
    found = Path(out.stdout.strip()).resolve()
    return out.returncode == 0 and found.is_relative_to(dest.resolve())


def run_file(dest: Path, test_file: str, stop_first: bool = True) -> Outcome:
    """``python -m pytest [-x] -q <file>`` in ``dest``."""
    if not (dest / test_file).is_file():
        return Outcome(True, f"{test_file} missing", 0.0)
    start = time.perf_counter()
    first_only = ["-x"] if stop_first else []
    try:
        out = subprocess.run(
            [sys.executable, "-m", "pytest", *first_only, "-q", "-p", "no:cacheprovider",
             test_file],
            cwd=dest, env=_env(dest), capture_output=True, text=True, check=False,
            timeout=TIMEOUT,
        )  # fmt: skip
    except subprocess.TimeoutExpired:
        return Outcome(True, f"timeout after {TIMEOUT} s", time.perf_counter() - start)
    seconds = time.perf_counter() - start
    if out.returncode == 0:
        return Outcome(False, "", seconds)
    lines = (out.stdout + out.stderr).splitlines()
    hits = [m.group(1) for line in lines if (m := re.match(r"(?:FAILED|ERROR) (\S+)", line))]
    names = tuple(dict.fromkeys(h.split("::", 1)[-1].split("[", 1)[0] for h in hits))
    first = hits[0].split("::", 1)[-1] if hits else f"pytest exit code {out.returncode}"
    return Outcome(True, first, seconds, names)


def _short(text: str, width: int) -> str:
    return text if len(text) <= width else text[: width - 1] + "…"


def main(argv: list[str] | None = None) -> int:
    """Run every mutation against the physics test files; print the table; return 0 or 1."""
    argv = list(sys.argv[1:] if argv is None else argv)
    only = set(argv[argv.index("--only") + 1 :]) if "--only" in argv else None
    try:
        every = load_mutations()
    except (OSError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    mutations = [m for m in every if only is None or m.name in only]
    files = files_to_run(mutations)
    complete = set(COMPLETE) | {_label(files, p) for m in mutations for p in m.caught_by}
    with tempfile.TemporaryDirectory(prefix="codesign-mutations-") as tmp:
        base = Path(tmp) / "baseline"
        make_copy(base)
        if not imports_copy(base):
            print("error: the copy's `import codesign` does not find the copy", file=sys.stderr)
            return 1
        dirs, errors = {}, {}
        for i, m in enumerate(mutations):
            dest = Path(tmp) / f"m{i:02d}"
            make_copy(dest)
            errors[m.name] = apply(m, dest)
            dirs[m.name] = dest
        jobs = [("baseline", base, f) for f in files]
        jobs += [(m.name, dirs[m.name], f) for m in mutations if not errors[m.name] for f in files]
        results: dict[tuple[str, str], Outcome] = {}
        start = time.perf_counter()
        with concurrent.futures.ThreadPoolExecutor(WORKERS) as pool:
            futures = {pool.submit(run_file, d, files[f], f not in complete): (name, f)
                       for name, d, f in jobs}  # fmt: skip
            for k, fut in enumerate(concurrent.futures.as_completed(futures), 1):
                key = futures[fut]
                results[key] = res = fut.result()
                verdict = f"fails ({res.first})" if res.failed else "passes"
                print(f"[{k}/{len(jobs)}] {key[0]}: {files[key[1]]} {verdict} "
                      f"in {res.seconds:.0f} s", file=sys.stderr, flush=True)  # fmt: skip
        wall = time.perf_counter() - start

    status = 0
    broken = [f for f in files if results[("baseline", f)].failed]
    if broken:
        status = 1
        for f in broken:
            print(f"error: unmutated {files[f]} fails: {results[('baseline', f)].first}")
    head = f"{'mutation':<46}" + "".join(f"{f:<11}" for f in files) + f"{'verdict':<9}named by"
    print(head)
    print("-" * len(head))
    for m in mutations:
        if errors[m.name]:
            status = 1
            cells = "".join(f"{'-':<11}" for _ in files)
            print(f"{_short(m.name, 45):<46}{cells}{'ERROR':<9}{errors[m.name]}")
            continue
        out = {f: results[(m.name, f)] for f in files}
        if m.caught_by:  # every named file must catch it
            named_files = [_label(files, p) for p in m.caught_by]
            missed = [f for f in named_files if not out[f].failed]
            caught = not missed
            hits = [out[f].first for f in named_files if out[f].failed]
            named = hits[0] if hits else "(no test)"
            if missed:
                named += "; not caught by " + ", ".join(files[f] for f in missed)
        else:
            by_model = [out[f].first for f in MODEL_FILES if out[f].failed]
            by_ref = [out[f].first for f in REFERENCE_FILES if out[f].failed]
            caught = bool(by_model) and bool(by_ref)
            named = by_model[0] if by_model else "(no test in test_model/test_seed000)"
            if not by_ref:
                named += "; no reference test"
        status = status if caught else 1
        cells = "".join(f"{'caught' if out[f].failed else 'passes':<11}" for f in files)
        print(f"{_short(m.name, 45):<46}{cells}{'caught' if caught else 'ESCAPED':<9}{named}")
    print("\ncaught: a test of " + " or ".join(FILES[f] for f in MODEL_FILES) + " fails and one of "
          + " or ".join(FILES[f] for f in REFERENCE_FILES))  # fmt: skip
    for m in mutations:
        if m.caught_by:
            print(f"  except {m.name}: a test of each of " + ", ".join(m.caught_by) + " fails")
    print("\nevery catching test of " + ", ".join(FILES[f] for f in COMPLETE)
          + " (and of a mutation's caught_by files):")  # fmt: skip
    for m in mutations:
        if not errors[m.name]:
            own = [_label(files, p) for p in m.caught_by if _label(files, p) not in COMPLETE]
            for f in (*COMPLETE, *own):
                names = results[(m.name, f)].tests
                print(f"  {m.name} / {f}: " + (", ".join(names) if names else "none"))
    print(f"\n{len(mutations)} mutations, {len(jobs)} test-file runs in {wall:.0f} s wall "
          f"({WORKERS} processes); exit status {status}")  # fmt: skip
    return status


if __name__ == "__main__":
    raise SystemExit(main())
