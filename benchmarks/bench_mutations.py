"""Mutation check of the physics tests: ``python -m benchmarks mutations``.

Each mutation is a plausible physics bug — a sign, a constant, an exponent, a
choice of point — written as exact textual substitutions in the package's
source. For every mutation the runner copies the package (``codesign/``,
``gripper_topologies/``, ``tests/``, ``studies/``, ``pyproject.toml``) to a
temporary directory, applies the substitutions there (never in the working
tree), and runs ``python -m pytest -q`` on each physics test file with that copy
as the working directory, so the copy is what ``import codesign`` finds
(``test_model``, ``test_seed000`` and ``test_reference`` run to the end, so every
test that catches the mutation is listed; the slower files stop at the first
failure, ``-x``).

A mutation is *caught* when it makes at least one test of ``tests/test_model.py``
or ``tests/test_seed000.py`` fail **and** at least one of the independent-reference
tests (``tests/test_reference.py``). It prints one row per mutation and returns 1
when a mutation escapes, when a substitution's text no longer occurs in the
source exactly as often as expected (the source moved on: update the pattern),
or when the unmutated copy does not pass (then nothing can be concluded).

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
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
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
}
MODEL_FILES = ("model", "seed000")  # one of these must catch it ...
REFERENCE_FILES = ("reference",)  # ... and one of these
COMPLETE = ("model", "seed000", "reference")  # run to the end: every catching test is listed


@dataclass(frozen=True)
class Mutation:
    """A named physics bug: ``(path, old, new, expected count)`` substitutions."""

    name: str
    edits: tuple[tuple[str, str, str, int], ...]


MUTATIONS = (
    Mutation("normal contact damping sign", (
        ("codesign/contact/_base.py",
         "* dn * _sqrt(dn, sym) + self.b_n * self._weight(dn) * dn_dot",
         "* dn * _sqrt(dn, sym) - self.b_n * self._weight(dn) * dn_dot", 1),
    )),
    Mutation("tangential contact damping sign", (
        ("codesign/contact/_laws.py",
         "f = self._k_t(R, sym) * _sqrt(dn, sym) * dt + self.b_t * self._weight(dn) * dt_dot",
         "f = self._k_t(R, sym) * _sqrt(dn, sym) * dt - self.b_t * self._weight(dn) * dt_dot", 1),
    )),
    Mutation("Walton constant halved (16 G -> 8 G)", (
        ("codesign/contact/_laws.py", "self._scale() * 16.0 * self.G",
         "self._scale() * 8.0 * self.G", 1),
    )),
    Mutation("Hertz exponent 3/2 -> 1", (
        ("codesign/contact/_base.py",
         "f = self._k_n(R, sym) * dn * _sqrt(dn, sym) + self.b_n",
         "f = self._k_n(R, sym) * dn + self.b_n", 1),
    )),
    Mutation("Walton material points at the overlap middle", (
        ("codesign/model.py", "x_star = geo_star.object_points[:, i]\n",
         "x_star = 0.5 * (geo_star.object_points[:, i] + geo_star.pad_points[:, i])\n", 1),
        ("codesign/model.py", "y_star = geo_star.pad_points[:, i]\n",
         "y_star = 0.5 * (geo_star.object_points[:, i] + geo_star.pad_points[:, i])\n", 1),
    )),
    Mutation("controller skew part transposed", (
        ("codesign/model.py", "eye, s = ca.DM.eye(n), ca.DM(np.asarray(S, dtype=float))",
         "eye, s = ca.DM.eye(n), ca.DM(np.asarray(S, dtype=float).T)", 1),
    )),
    Mutation("gravity sign (object weight)", (
        ("codesign/model.py", 's["wrench"][:2] + s["mass"] * s["gravity"]',
         's["wrench"][:2] - s["mass"] * s["gravity"]', 2),
    )),
    Mutation("gravity sign (link weights)", (
        ("codesign/kinematics/_forward.py", "V = V - mass * ca.dot(g, com)",
         "V = V + mass * ca.dot(g, com)", 1),
    )),
    Mutation("curvature sign", (
        ("codesign/model.py", "kappa, r = curvature[i], radii[i]",
         "kappa, r = -curvature[i], radii[i]", 1),
    )),
    Mutation("criterion without its gamma^2 term", (
        ("codesign/stability/_criterion.py",
         "ratio = np.where(q == 0, 0.0, q * (q + delta) / alpha)",
         "ratio = np.where(q == 0, 0.0, q * delta / alpha)", 1),
        ("codesign/stability/_criterion.py",
         "ratio = (gamma**2 + beta * gamma * delta) / (alpha * beta**2)",
         "ratio = (beta * gamma * delta) / (alpha * beta**2)", 1),
    )),
)  # fmt: skip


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
    mutations = [m for m in MUTATIONS if only is None or m.name in only]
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
        jobs = [("baseline", base, f) for f in FILES]
        jobs += [(m.name, dirs[m.name], f) for m in mutations if not errors[m.name] for f in FILES]
        results: dict[tuple[str, str], Outcome] = {}
        start = time.perf_counter()
        with concurrent.futures.ThreadPoolExecutor(WORKERS) as pool:
            futures = {pool.submit(run_file, d, FILES[f], f not in COMPLETE): (name, f)
                       for name, d, f in jobs}  # fmt: skip
            for k, fut in enumerate(concurrent.futures.as_completed(futures), 1):
                key = futures[fut]
                results[key] = res = fut.result()
                verdict = f"fails ({res.first})" if res.failed else "passes"
                print(f"[{k}/{len(jobs)}] {key[0]}: {FILES[key[1]]} {verdict} "
                      f"in {res.seconds:.0f} s", file=sys.stderr, flush=True)  # fmt: skip
        wall = time.perf_counter() - start

    status = 0
    broken = [f for f in FILES if results[("baseline", f)].failed]
    if broken:
        status = 1
        for f in broken:
            print(f"error: unmutated {FILES[f]} fails: {results[('baseline', f)].first}")
    head = f"{'mutation':<46}" + "".join(f"{f:<11}" for f in FILES) + f"{'verdict':<9}named by"
    print(head)
    print("-" * len(head))
    for m in mutations:
        if errors[m.name]:
            status = 1
            cells = "".join(f"{'-':<11}" for _ in FILES)
            print(f"{_short(m.name, 45):<46}{cells}{'ERROR':<9}{errors[m.name]}")
            continue
        out = {f: results[(m.name, f)] for f in FILES}
        by_model = [out[f].first for f in MODEL_FILES if out[f].failed]
        by_ref = [out[f].first for f in REFERENCE_FILES if out[f].failed]
        caught = bool(by_model) and bool(by_ref)
        status = status if caught else 1
        cells = "".join(f"{'caught' if out[f].failed else 'passes':<11}" for f in FILES)
        named = by_model[0] if by_model else "(no test in test_model/test_seed000)"
        if not by_ref:
            named += "; no reference test"
        print(f"{_short(m.name, 45):<46}{cells}{'caught' if caught else 'ESCAPED':<9}{named}")
    print("\nevery catching test of " + " and ".join(FILES[f] for f in COMPLETE) + ":")
    for m in mutations:
        if not errors[m.name]:
            for f in COMPLETE:
                names = results[(m.name, f)].tests
                print(f"  {m.name} / {f}: " + (", ".join(names) if names else "none"))
    print(f"\n{len(mutations)} mutations, {len(jobs)} test-file runs in {wall:.0f} s wall "
          f"({WORKERS} processes); exit status {status}")  # fmt: skip
    return status


if __name__ == "__main__":
    raise SystemExit(main())
