"""Harness code shared by the tests and the benchmarks: kill runs, compare results files.

The tests import it directly (``import harness``); ``benchmarks/bench_kills.py``
and ``benchmarks/compare_results.py`` load it from this file, so the tests never
import a benchmark.

- **Killing runs** (``tests/test_crash.py``, ``python -m benchmarks kills``):
  :data:`HOOKS` count codesign's write calls in a child process and die at the
  n-th one; :func:`kill_run` runs the tiny study and kills it as a :class:`Kill`
  says (injected death or a real signal); :func:`judge` resumes the killed file in
  a fresh process and compares it with a reference; :func:`processes_tagged`
  finds what a killed run left behind.
- **Comparing results files** (``tests/test_app_run.py``, ``python -m
  benchmarks.compare_results``): :func:`compare` lists every difference of two
  files, dataset by dataset, skipping what differs between any two runs.
- **Other starts for the refinement** (``tests/test_synthesis.py``, ``python -m
  benchmarks refine``): :func:`restarted` re-solves the rows the refinement starts
  from under another objective of the per-pair NLP.

Import convention::

    import harness as H
"""

from __future__ import annotations

import json
import os
import select
import signal
import subprocess
import sys
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np

__all__ = [
    "CHILD",
    "HOOKS",
    "JUDGE",
    "Kill",
    "Outcome",
    "compare",
    "judge",
    "kill_run",
    "processes_tagged",
    "restarted",
    "run_counted",
]

ROOT = Path(__file__).resolve().parents[1]
TINY = ROOT / "tests" / "data" / "tiny_fixture.toml"
TAG = "CODESIGN_KILL_TAG"
"""Environment variable marking every process of one killed run (inherited by its workers)."""
GRACE = 10.0
"""Seconds a killed run's other processes get to end before they count as orphans [s]."""

# Hooks for a child process: count codesign's writes, die at the n-th one
# (CODESIGN_KILL_AT; 0 = count them all and write their labels to CODESIGN_KILL_LOG).
HOOKS = r"""
import json, os, sys
AT = int(os.environ.get("CODESIGN_KILL_AT", "0"))
LOG = os.environ.get("CODESIGN_KILL_LOG", "")
count, labels = [0], []
_write = os.write
_results = os.sep + os.path.join("codesign", "results") + os.sep


def _ours(frame):
    return frame.f_globals.get("__name__", "").startswith("codesign")


def _label():
    f, last = sys._getframe(2), "?"
    while f is not None:
        if _results in f.f_code.co_filename:
            last = f.f_code.co_name
        elif last != "?":
            break
        f = f.f_back
    return last


def _die(n, label):
    if LOG:
        with open(LOG, "w") as out:
            json.dump({"died_at": n, "label": label}, out)
    os._exit(137)


def _hook(owner, name, torn=False):
    original = getattr(owner, name)

    def hooked(*args, **kwargs):
        if not _ours(sys._getframe(1)):
            return original(*args, **kwargs)
        n = count[0] + 1
        label = f"{name}@{_label()}"
        if torn and n == AT:
            data = bytes(args[1])
            original(args[0], data[: len(data) // 2])
            _die(n, label + " (torn)")
        result = original(*args, **kwargs)
        count[0] = n
        if AT == 0:
            labels.append(label)
        elif n == AT:
            _die(n, label)
        return result

    setattr(owner, name, hooked)


import h5py
from h5py._hl.attrs import AttributeManager
from h5py._hl.dims import DimensionProxy

for owner, names in ((h5py.File, ("__init__", "flush", "close")),
                     (h5py.Group, ("create_dataset", "create_group", "require_group",
                                   "__delitem__", "copy")),
                     (h5py.Dataset, ("__setitem__", "resize", "make_scale")),
                     (AttributeManager, ("__setitem__", "create", "__delitem__")),
                     (DimensionProxy, ("attach_scale",))):
    for name in names:
        _hook(owner, name)
_hook(os, "write", torn=True)
for name in ("fsync", "replace", "rename", "link", "truncate", "ftruncate", "unlink"):
    _hook(os, name)

if AT == 0 and LOG:
    import atexit

    def _dump():
        with open(LOG, "w") as out:
            json.dump({"calls": count[0], "labels": labels}, out)

    atexit.register(_dump)
"""

# The child: the hooks, then the command line.
CHILD = (
    HOOKS
    + r"""
from codesign.cli import main

sys.exit(main(sys.argv[1:]))
"""
)

# The judge: resume a killed file in a fresh process and compare it with the reference.
JUDGE = r"""
import contextlib, io, json, sys
import numpy as np
from codesign import results
from codesign.cli import main

study, path, reference = sys.argv[1:4]
COMPARED = ("feasible", "certified", "margin", "decay_rate", "status", "message", "iterations",
            "attempts", "objective", "reach_residual", "dims", "q_g", "gains", "dn", "slopes",
            "f_n", "f_t", "tau_star")
DESIGN = ("dims", "gains", "q", "Kp", "Kd", "D", "margin", "decay_rate")


def tables(p):
    out = {}
    with results.open(p, warn=False) as f:
        out["complete"] = np.asarray(f.complete)
        for name, table in f.feasibility.tables.items():
            for key in COMPARED:
                out[f"{name}.{key}"] = np.asarray(getattr(table, key))
        for d, view in f.designs.items():
            for key in DESIGN:
                out[f"{d}.{key}"] = np.asarray(getattr(view, key))
    return out


err = io.StringIO()
try:
    with contextlib.redirect_stderr(err):
        rc = main(["run", study, "--resume", "--workers", "1", "--quiet", "--output", path])
except BaseException as exc:
    rc, err = 3, io.StringIO(f"{type(exc).__name__}: {exc}")
verdict = {"rc": rc, "stderr": " ".join(err.getvalue().split())[-300:]}
if rc not in (0, 1):
    verdict["verdict"] = "refused"
else:
    try:
        a, b = tables(reference), tables(path)
        same = a.keys() == b.keys() and all(
            np.array_equal(a[k], b[k], equal_nan=a[k].dtype.kind in "fc") for k in a)
        verdict["verdict"] = "identical" if same else "differed"
        if not same:
            verdict["keys"] = sorted(k for k in a.keys() | b.keys() if k not in a or k not in b
                                     or not np.array_equal(a[k], b[k],
                                                           equal_nan=a[k].dtype.kind in "fc"))[:5]
    except BaseException as exc:
        verdict.update(verdict="refused", stderr=f"reading: {type(exc).__name__}: {exc}"[:300])
print(json.dumps(verdict))
"""


@dataclass(frozen=True)
class Kill:
    """One way to kill a run.

    ``kind`` is ``"inject"`` (die at write call ``at``) or a signal name
    (``"SIGKILL"``, ``"SIGTERM"``, ``"SIGINT"``) sent ``delay`` seconds after start.
    """

    kind: str
    workers: int = 1
    at: int = 0
    delay: float = 0.0
    label: str = ""


@dataclass
class Outcome:
    """What one kill did and how its resume went."""

    kill: Kill
    returncode: int | None = None
    stderr: str = ""
    died_at: str = ""
    status: str = ""
    verdict: str = ""
    resume: dict = field(default_factory=dict)
    orphans: int = 0
    pipe_closed: bool = True
    signalled_at: float | None = None
    ended_at: float | None = None

    @property
    def clean_stop(self) -> bool:
        """Stopped on its signal with exit 128 + signal, one line, status ``interrupted``."""
        if self.kill.kind not in ("SIGTERM", "SIGINT"):
            return False
        signum = getattr(signal, self.kill.kind)
        return (self.returncode == 128 + signum and len(self.stderr.strip().splitlines()) == 1
                and self.status == "interrupted")  # fmt: skip


def _env(code: Path, **extra: str) -> dict:
    env = {k: v for k, v in os.environ.items() if not k.startswith("CODESIGN_KILL")}
    env.update(PYTHONPATH=str(code), PYTHONUNBUFFERED="1", **extra)
    return env


def processes_tagged(tag: str) -> list[int]:
    """Pids of the live (not zombie) processes whose environment holds ``TAG=tag`` (Linux /proc)."""
    needle = f"{TAG}={tag}".encode()
    pids = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit() or int(entry) == os.getpid():
            continue
        try:
            with open(f"/proc/{entry}/environ", "rb") as f:
                if needle not in f.read().split(b"\0"):
                    continue
            with open(f"/proc/{entry}/stat", "rb") as f:
                if f.read().rsplit(b")", 1)[1].split()[0] == b"Z":
                    continue
        except OSError:
            continue
        pids.append(int(entry))
    return pids


def _argv(study: Path, path: Path, workers: int, quiet: bool = True) -> list[str]:
    argv = ["run", str(study), "--workers", str(workers), "--output", str(path)]
    return [*argv, "--quiet"] if quiet else argv


def run_counted(code: Path, study: Path, tmp: Path, workers: int = 1) -> dict:
    """Run the study once with the hooks counting: ``{"calls", "labels", "seconds"}``."""
    log, path = tmp / f"count{workers}.json", tmp / f"count{workers}.h5"
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", CHILD, *_argv(study, path, workers)],
                          env=_env(code, CODESIGN_KILL_LOG=str(log)), capture_output=True,
                          text=True, timeout=600, cwd=tmp)  # fmt: skip
    if proc.returncode not in (0, 1):
        raise RuntimeError(f"counting run failed ({proc.returncode}): {proc.stderr[-2000:]}")
    out = json.loads(log.read_text())
    out["seconds"] = time.perf_counter() - start
    return out


def _read_until_eof(stream, deadline: float) -> tuple[bytes, bool]:
    data = b""
    while time.monotonic() < deadline:
        ready, _, _ = select.select([stream], [], [], 0.2)
        if ready:
            chunk = os.read(stream.fileno(), 65536)
            if not chunk:
                return data, True
            data += chunk
    return data, False


def kill_run(kill: Kill, code: Path, study: Path, path: Path, timeout: float = 300.0) -> Outcome:
    """Run the study into ``path`` and kill it as ``kill`` says; the file is left for resuming.

    Returns the outcome without the resume verdict (see :func:`judge`).
    """
    tag = uuid.uuid4().hex
    log = path.with_suffix(".kill.json")
    env = _env(code, **{TAG: tag})
    if kill.kind == "inject":
        env.update(CODESIGN_KILL_AT=str(kill.at), CODESIGN_KILL_LOG=str(log))
        cmd = [sys.executable, "-c", CHILD, *_argv(study, path, kill.workers)]
    else:
        cmd = [sys.executable, "-m", "codesign", *_argv(study, path, kill.workers)]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            start_new_session=True, cwd=path.parent)  # fmt: skip
    out, closed, start, signalled = b"", False, time.monotonic(), None
    try:
        if kill.kind != "inject":
            data, closed = _read_until_eof(proc.stdout, start + kill.delay)
            out += data
            if not closed and proc.poll() is None:
                signum = getattr(signal, kill.kind)
                signalled = time.monotonic() - start
                if kill.kind == "SIGINT":
                    os.killpg(proc.pid, signum)  # a terminal sends Ctrl-C to the whole group
                else:
                    proc.send_signal(signum)
        proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
    ended = time.monotonic() - start
    data, closed = _read_until_eof(proc.stdout, time.monotonic() + GRACE)
    out += data
    proc.stdout.close()
    orphans = processes_tagged(tag)
    for pid in orphans:  # clean up what the killed run left (only processes it started)
        try:
            os.kill(pid, signal.SIGKILL)
        except OSError:
            pass
    outcome = Outcome(kill, proc.returncode, out.decode(errors="replace")[-2000:],
                      orphans=len(orphans), pipe_closed=closed, signalled_at=signalled,
                      ended_at=ended)  # fmt: skip
    if log.exists():
        try:
            outcome.died_at = json.loads(log.read_text()).get("label", "")
        except ValueError:
            pass
    outcome.status = _status(path)
    return outcome


def _status(path: Path) -> str:
    if not path.exists():
        return "<no file>"
    try:
        with h5py.File(path, "r") as f:
            value = f.attrs.get("status", "<none>")
            return value.decode() if isinstance(value, bytes) else str(value)
    except Exception as exc:  # a damaged file: say so
        return f"<unreadable: {type(exc).__name__}>"


def judge(code: Path, study: Path, path: Path, reference: Path) -> dict:
    """Resume ``path`` in a fresh process and compare it with ``reference``: the verdict."""
    proc = subprocess.run([sys.executable, "-c", JUDGE, str(study), str(path), str(reference)],
                          env=_env(code), capture_output=True, text=True, timeout=600,
                          cwd=path.parent)  # fmt: skip
    try:
        return json.loads(proc.stdout.strip().splitlines()[-1])
    except (ValueError, IndexError):
        return {"verdict": "refused", "rc": proc.returncode,
                "stderr": " ".join(proc.stderr.split())[-300:]}  # fmt: skip


# ---- comparing results files ----

SKIP_GROUPS = ("timings",)
SKIP_NAMES = ("solve_time", "wall_time")
SKIP_ROOT_ATTRS = ("created", "finished", "git_hash", "codesign_version")
REFERENCE_ATTRS = ("DIMENSION_LIST", "REFERENCE_LIST")
"""Object references of dimension scales: file addresses, compared as scale names instead."""


def _equal(a, b, rtol: float) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape:
        return False
    if a.dtype.kind in "fc" and b.dtype.kind in "fc":
        return bool(np.allclose(a, b, rtol=rtol, atol=0.0, equal_nan=True))
    return bool(np.array_equal(a, b))


def compare(path_a, path_b, *, rtol: float = 0.0, ignore: tuple[str, ...] = ()) -> list[str]:
    """Differences between two results files, one string each (empty: equal).

    Parameters
    ----------
    path_a, path_b : path-like
    rtol : float
        Relative tolerance for floating-point values [-].
    ignore : tuple of str
        Dataset or attribute names (last path component) to skip as well.
    """
    out: list[str] = []
    skip = set(SKIP_NAMES) | set(ignore)
    with h5py.File(path_a, "r") as fa, h5py.File(path_b, "r") as fb:

        def attrs(name, oa, ob, root=False):
            for key in oa.attrs:
                if key in skip or key in REFERENCE_ATTRS or (root and key in SKIP_ROOT_ATTRS):
                    continue
                if key not in ob.attrs:
                    out.append(f"{name}: attribute {key!r} missing in B")
                elif not _equal(oa.attrs[key], ob.attrs[key], rtol):
                    out.append(f"{name}: attribute {key!r} differs")

        attrs("/", fa, fb, root=True)

        def visit(name, obj):
            parts = name.split("/")
            if parts[0] in SKIP_GROUPS or parts[-1] in skip:
                return
            if name not in fb:
                out.append(f"/{name}: missing in B")
                return
            other = fb[name]
            if isinstance(obj, h5py.Dataset):
                if not isinstance(other, h5py.Dataset):
                    out.append(f"/{name}: a dataset in A, a group in B")
                    return
                if obj.dtype.kind != other.dtype.kind:
                    out.append(f"/{name}: dtype {obj.dtype} vs {other.dtype}")
                elif not _equal(obj[()], other[()], rtol):
                    out.append(f"/{name}: values differ")
                scales = [[s.name.rsplit("/", 1)[-1] for s in d.values()] for d in obj.dims]
                if scales != [[s.name.rsplit("/", 1)[-1] for s in d.values()] for d in other.dims]:
                    out.append(f"/{name}: attached dimension scales differ")
            attrs(f"/{name}", obj, other)

        fa.visititems(visit)

        def extra(name, obj):
            parts = name.split("/")
            if parts[0] in SKIP_GROUPS or parts[-1] in skip:
                return
            if name not in fa:
                out.append(f"/{name}: only in B")

        fb.visititems(extra)
    return out


def restarted(result, objective: str):
    """A synthesis' per-object tables with the rows the refinement starts from
    re-solved under another ``objective`` of the per-pair NLP: another feasible
    start (other dimensions, gains and squeeze for the same combinations).

    The refinement starts from each object's best-margin rows of its cell
    (``refine_per_object`` of them); the ranking reads only the margins, which are
    kept, so it starts from exactly the re-solved rows. A row whose solve fails
    keeps its own. Returns ``(tables, replaced)``: ``replaced`` counts the rows
    that changed (0: no other start at all).
    """
    from dataclasses import replace

    from codesign.nlp import build_nlp
    from codesign.synthesis import solvers_for
    from codesign.synthesis._serve import _ranked

    spec, cell = result.spec, result.best_cell
    lower, upper = spec.cell_bounds()
    nlp = build_nlp(solvers_for(spec).problem, replace(spec.options, objective=objective,
                                                       ipopt=(("max_iter", 3000),)))  # fmt: skip
    tables, replaced = [], 0
    for st in result.studies:
        arrays = {k: getattr(st, k).copy() for k in ("dims", "q_g", "gains", "dn", "slopes")}
        for j in _ranked(spec, st, cell):
            comb = replace(st.combination(spec, j), dn=st.dn[j, cell], slopes=st.slopes[j, cell])
            res = nlp.solve(comb, lower[cell], upper[cell], dims0=st.dims[j, cell],
                            q_g0=st.q_g[j, cell], gains0=st.gains[j, cell])  # fmt: skip
            if res.success:
                replaced += 1
                for key in arrays:
                    arrays[key][j, cell] = getattr(res.verification, key)
        tables.append(replace(st, **arrays))
    return tuple(tables), replaced
