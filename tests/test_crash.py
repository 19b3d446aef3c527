"""Crash safety: a results file survives any death of its writer and resumes identically.

Deaths are injected deterministically (the fault-injection hooks of
``tests/harness.py``, shared with ``benchmarks/bench_kills.py``: the child
process dies with ``os._exit`` right after the n-th write call of codesign —
h5py writes, attributes, groups, flushes, and the ``os.write``/``fsync``/
``replace``/``link``/``unlink`` of the writer's own commits and journal — or
half-way through an ``os.write``), and
real SIGKILL, SIGTERM and SIGINT are sent to real runs. Every killed file is
resumed and compared with an uninterrupted one: the synthetic writer run of
``tests/test_results.py`` file against file, and the tiny study's feasibility
tables and designs as in ``tests/test_app_run.py``. Signals must stop a run at
a safe point with exit 128 + signal and one line, and a killed ``--workers 2``
run must leave no process behind. ``python -m benchmarks kills`` runs 100 such
kills; these tests are a representative subset.

Import convention::

    import codesign as cds
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path

import h5py
import harness as H
import numpy as np
import pytest
import test_results as T
from test_app_run import TINY, _assert_same, _tables
from test_results_explore import _RegionStub

from codesign import results
from codesign._runtime import selftest as _selftest
from codesign.cli import main
from codesign.errors import ResultsError, RunInterrupted
from codesign.parallel import ProcessExecutor, SerialExecutor
from codesign.results import ResultsWriter
from codesign.results import _storage as S

ROOT = Path(__file__).resolve().parents[1]
TESTS = ROOT / "tests"


# the synthetic writer run of tests/test_results.py, in a child with the hooks;
# argv: the file, and "eager" to commit at every change instead of every 10 s
WRITER_CHILD = (
    H.HOOKS
    + r"""
sys.path.insert(0, os.environ["CODESIGN_TESTS"])
from pathlib import Path
import test_results as T
T._commit_mode(sys.argv[2])
T._uninterrupted(Path(sys.argv[1]))
"""
)


def _env(**extra) -> dict:
    env = {k: v for k, v in os.environ.items() if not k.startswith("CODESIGN_KILL")}
    return {**env, "PYTHONPATH": str(ROOT), "CODESIGN_TESTS": str(TESTS), **extra}


def _sidecars(path: Path) -> list[Path]:
    """The journal and temporary files beside a results file."""
    return sorted(p for p in path.parent.iterdir() if p.name != path.name and path.name in p.name)


# ---------------------------------------------------------------------------
# the writer, killed at injected points
# ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    """The synthetic run, uninterrupted."""
    return T._uninterrupted(tmp_path_factory.mktemp("reference") / "run.h5")


@pytest.fixture(scope="module")
def writer_calls(tmp_path_factory) -> dict[str, list[str]]:
    """Labels (``call@writer_method``) of every hooked call of the synthetic run, per mode."""
    tmp = tmp_path_factory.mktemp("count")
    out = {}
    for mode in ("rare", "eager"):
        log = tmp / f"{mode}.json"
        assert _forked_writer(tmp / f"{mode}.h5", mode, 0, log) == 0
        out[mode] = json.loads(log.read_text())["labels"]
    return out


def _nth(labels: list[str], label: str, occurrence: int) -> int:
    """The call number (1-based) of the ``occurrence``-th call labelled ``label`` (-1: last)."""
    hits = [i + 1 for i, lab in enumerate(labels) if lab == label]
    assert hits, f"no call {label!r} in {sorted(set(labels))}"
    return hits[occurrence]


def _forked_writer(path: Path, mode: str, at: int, log: Path) -> int:
    """The synthetic run of :data:`WRITER_CHILD` in a forked child of this process
    (the same hooks and commit mode, without a fresh interpreter's second of start-up),
    told to die at write call ``at`` (0: count every call and write their labels to
    ``log``): the child's exit code."""
    pid = os.fork()
    if pid == 0:  # the child: never returns into pytest
        code = 1
        try:
            os.environ.update(CODESIGN_KILL_AT=str(at), CODESIGN_KILL_LOG=str(log))
            hooks = {"__name__": "codesign_kill_hooks"}
            exec(compile(H.HOOKS, "<hooks>", "exec"), hooks)
            T._commit_mode(mode)
            T._uninterrupted(path)
            if at == 0:  # counted every call: their labels
                log.write_text(json.dumps({"calls": hooks["count"][0], "labels": hooks["labels"]}))
            code = 0
        except BaseException:
            import traceback

            traceback.print_exc()
            sys.stderr.flush()
        finally:
            os._exit(code)
    _, status = os.waitpid(pid, 0)
    return os.waitstatus_to_exitcode(status)


def _kill_writer_and_resume(tmp: Path, mode: str, at: int) -> Path:
    path = tmp / f"killed-{mode}-{at}.h5"
    code = _forked_writer(path, mode, at, tmp / f"died-{mode}-{at}.json")
    assert code == 137, f"the child did not die at call {at} (exit {code})"
    if not path.exists():  # died before the file was created: a resume starts afresh
        T._uninterrupted(path)
    else:
        with results.open(path, warn=False) as res:  # every killed file opens
            done = res.complete
        if not done:
            T._resume_and_finish(path)
    return path


# (label, occurrence, mode): each a place where an unsafe writer used to break the file
SLOW = pytest.mark.slow
INJECTED = [
    pytest.param("link@__init__", 0, "rare", marks=SLOW),  # the file appears
    pytest.param("create_dataset@write_object", 3, "rare", marks=SLOW),  # declarations in memory
    pytest.param("replace@start_feasibility", 0, "rare", marks=SLOW),  # tables, no unit yet
    ("write@append_feasibility", 1, "rare"),  # a torn journal record: its unit is redone
    pytest.param("fsync@append_feasibility", 2, "rare", marks=SLOW),  # journalled, not in file
    ("attach_scale@write_map", 0, "rare"),  # inside write_map (once made the file unwalkable)
    pytest.param("replace@complete", 0, "rare", marks=SLOW),  # complete, journal not deleted
    ("write@append_feasibility", 3, "eager"),  # 2nd commit's temporary file, torn
    pytest.param("replace@write_design", 1, "eager", marks=SLOW),  # a design committed
    pytest.param("__setitem__@write_design", -1, "eager", marks=SLOW),  # half a design in memory
]


@pytest.mark.parametrize(("label", "occurrence", "mode"), INJECTED)
@pytest.mark.slow
def test_a_writer_killed_at_a_write_resumes_to_the_uninterrupted_file(
    label, occurrence, mode, reference, writer_calls, tmp_path
):
    at = _nth(writer_calls[mode], label, occurrence)
    path = _kill_writer_and_resume(tmp_path, mode, at)
    T._assert_same_files(reference, path)
    left = [p.name for p in _sidecars(path)]
    if label == "replace@complete":  # died between the final commit and deleting the journal
        assert left == [path.name + ".journal"]  # ignored beside a complete file
    else:
        assert left == [], "a finished writer leaves no journal or temporary file"


@pytest.mark.slow
@pytest.mark.parametrize(  # the two sweeps are the file's longest tests: one group each
    "mode",
    [pytest.param(m, marks=pytest.mark.xdist_group(f"crash_sweep_{m}")) for m in ("rare", "eager")],
)
def test_a_writer_killed_at_every_hundredth_write_resumes_identically(
    mode, reference, writer_calls, tmp_path
):
    # every 100th of the writer's calls, 14 per mode (``python -m benchmarks kills``
    # kills a run at 100 points, half of them aimed at each writer method in turn)
    want = T._snapshot(reference)
    for at in range(1, len(writer_calls[mode]) + 1, 100):
        path = _kill_writer_and_resume(tmp_path, mode, at)
        T._assert_same_files(want, path)


@pytest.mark.slow
def test_a_torn_or_missing_journal_only_costs_the_units_it_held(reference, tmp_path):
    path = tmp_path / "torn.h5"
    child = WRITER_CHILD.replace(
        "T._uninterrupted(Path(sys.argv[1]))",
        "w = T.ResultsWriter(Path(sys.argv[1]), T.STUDY_TOML, 'unit')\n"
        "T._declare(w)\n"
        "for chunk in T._chunks()[:3]:\n"
        "    w.append_feasibility(chunk)\n"
        "os._exit(137)\n",
    )
    proc = subprocess.run([sys.executable, "-c", child, str(path), "rare"], env=_env(),
                          capture_output=True, text=True, cwd=tmp_path)  # fmt: skip
    assert proc.returncode == 137, proc.stderr[-3000:]
    journal = S.journal_path(path)
    with h5py.File(path, "r") as f:  # the file on disk: the tables, no unit
        assert f.attrs["status"] == "running" and not f["feasibility/ellipse/done"][()].any()
    with results.open(path, warn=False) as res:  # the reader folds the journal in
        assert res.feasibility["ellipse"].done.all()  # 3 chunks: combinations 0-2, 3-5, 6
    missing = tmp_path / "missing.h5"
    missing.write_bytes(path.read_bytes())
    journal.write_bytes(journal.read_bytes()[:-7])  # the last record torn
    with ResultsWriter.resume(path) as writer:
        assert writer.pending("ellipse").tolist() == [6], "only the torn chunk is undone"
    with ResultsWriter.resume(missing) as writer:  # no journal at all: every unit undone
        assert writer.pending("ellipse").tolist() == list(range(7))
    for p in (path, missing):
        T._resume_and_finish(p)
        T._assert_same_files(reference, p)


@pytest.mark.slow
def test_a_journal_of_another_run_is_ignored(reference, tmp_path):
    first, second = tmp_path / "a.h5", tmp_path / "b.h5"
    T._start_and_stop(first, n_chunks=2)
    T._start_and_stop(second, n_chunks=1)
    # a journal with units of run "a" beside file "b" (e.g. files copied around)
    with ResultsWriter.resume(first) as writer:
        writer.append_feasibility(T._chunks()[0])
        S.journal_path(second).write_bytes(S.journal_path(first).read_bytes())
    with results.open(second, warn=False) as res:
        assert res.feasibility["ellipse"].done.sum() == 0
    T._resume_and_finish(second)
    T._assert_same_files(reference, second)


def test_a_complete_file_has_no_journal_and_no_bookkeeping_attributes(reference):
    assert _sidecars(reference) == []
    with h5py.File(reference, "r") as f:
        assert f.attrs["format_version"] == results.FORMAT_VERSION == "1.3"
        assert "run_id" not in f.attrs and "journal_seq" not in f.attrs


@pytest.mark.slow
def test_a_file_behind_a_symbolic_link_is_committed_behind_it(reference, tmp_path):
    target, link = tmp_path / "store" / "run.h5", tmp_path / "run.h5"
    target.parent.mkdir()
    link.symlink_to(target)
    T._start_and_stop(link, n_chunks=2)
    T._resume_and_finish(link)
    assert link.is_symlink() and target.is_file()
    T._assert_same_files(reference, target)


@pytest.mark.slow
def test_an_interrupted_run_is_marked_interrupted_and_resumes(reference, tmp_path):
    path = tmp_path / "interrupted.h5"
    with pytest.raises(RunInterrupted):
        with ResultsWriter(path, T.STUDY_TOML, "unit") as writer:
            T._declare(writer)
            writer.append_feasibility(T._chunks()[0])
            raise RunInterrupted("stopped on SIGTERM", signal.SIGTERM)
    assert _sidecars(path) == []
    with pytest.warns(results.IncompleteResultsWarning, match="interrupted"):
        with results.open(path) as res:
            assert res.status == "interrupted" and not res.complete
    T._resume_and_finish(path)
    T._assert_same_files(reference, path)


@pytest.mark.slow
def test_a_second_writer_of_a_file_fails_with_one_line_naming_the_first(tmp_path, capsys):
    path = tmp_path / "busy.h5"
    child = WRITER_CHILD.replace(
        "T._uninterrupted(Path(sys.argv[1]))",
        "w = T.ResultsWriter(Path(sys.argv[1]), T.STUDY_TOML, 'unit')\n"
        "print('open', flush=True)\n"
        "sys.stdin.read()\n",
    )
    proc = subprocess.Popen([sys.executable, "-c", child, str(path), "rare"], env=_env(),
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)  # fmt: skip
    try:
        assert proc.stdout.readline().strip() == "open"
        with pytest.raises(ResultsError, match=rf"being written by another codesign run \(pid {proc.pid}\)"):  # fmt: skip  # noqa: E501
            ResultsWriter.resume(path)
        with pytest.raises(ResultsError, match="being written"):
            ResultsWriter(tmp_path / "busy.h5", T.STUDY_TOML, "unit", overwrite=True)
        before = path.read_bytes()
        with pytest.raises(ResultsError, match="being written by another codesign run"):
            results.append_region_map(path, "regions", _RegionStub())  # codesign map
        assert path.read_bytes() == before
        # the command line: one line, exit 2
        argv = ["run", str(TINY), "--force-resume", "--quiet", "--output", str(path)]
        assert main(argv) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "being written by another codesign run" in err
        with results.open(path, warn=False) as res:  # readers are never locked out
            assert res.status == "running"
    finally:
        proc.stdin.close()
        proc.wait(timeout=60)
        proc.stdout.close()
    with ResultsWriter.resume(path) as writer:  # the lock went with the process
        assert writer.status == "running"


# ---------------------------------------------------------------------------
# a map appended to a finished file, killed at injected points
# ---------------------------------------------------------------------------

# append the region map of argv[2] (a .npz, its units and axes in argv[3]) to argv[1],
# rebuilt as an xarray.Dataset: the child does not import codesign.maps
APPEND_CHILD = (
    H.HOOKS
    + r"""
from types import SimpleNamespace as NS
import numpy as np
import xarray as xr
from codesign import results
data, spec = np.load(sys.argv[2]), json.loads(sys.argv[3])
parts = {kind: {n: (tuple(d), data[n], {"units": u}) for n, u, d, k in spec if k == kind}
         for kind in ("coord", "data")}
dataset = xr.Dataset(parts["data"], coords=parts["coord"], attrs={"axes": ("s1", "s2")})
results.append_region_map(sys.argv[1], "appended", NS(to_dataset=lambda: dataset))
"""
)


def _append_child(tmp: Path) -> list[str]:
    """The child's command line for :data:`APPEND_CHILD` (with the stub's map in ``tmp``)."""
    dataset = _RegionStub().to_dataset()
    arrays = [(n, a, "coord") for n, a in dataset.coords.items()]
    arrays += [(n, a, "data") for n, a in dataset.data_vars.items()]
    np.savez(tmp / "map.npz", **{n: np.asarray(a.values) for n, a, _ in arrays})
    spec = json.dumps([(n, a.attrs["units"], list(a.dims), k) for n, a, k in arrays])
    return [sys.executable, "-c", APPEND_CHILD, "", str(tmp / "map.npz"), spec]


@pytest.mark.slow
def test_a_map_append_killed_at_any_write_leaves_the_old_file_or_the_whole_new_map(
    reference, tmp_path
):
    base = tmp_path / "base.h5"
    base.write_bytes(reference.read_bytes())
    log = tmp_path / "count.json"
    cmd = _append_child(tmp_path)
    cmd[3] = str(base)
    proc = subprocess.run(cmd, env=_env(CODESIGN_KILL_LOG=str(log)), capture_output=True,
                          text=True, cwd=tmp_path)  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]
    labels = json.loads(log.read_text())["labels"]
    appended = tmp_path / "appended.h5"
    base.rename(appended)  # the uninterrupted append
    assert _sidecars(appended) == [], "the lock's journal is removed again"
    with results.open(appended) as res:
        assert res.complete and "appended" in res.regions
    points = {  # a dataset in memory, the image half written, renamed (the lock's journal left)
        "create_dataset": _nth(labels, "create_dataset@append_region_map", 2),
        "write (torn)": _nth(labels, "write@append_region_map", 0),
        "replace": _nth(labels, "replace@append_region_map", 0),
    }
    old = reference.read_bytes()
    for what, at in points.items():
        path = tmp_path / f"killed-{at}.h5"
        path.write_bytes(old)
        cmd[3] = str(path)
        proc = subprocess.run(cmd, env=_env(CODESIGN_KILL_AT=str(at)), capture_output=True,
                              cwd=tmp_path)  # fmt: skip
        assert proc.returncode == 137, (what, proc.stderr[-3000:])
        if what == "replace":  # renamed: the whole new map
            T._assert_same_files(appended, path)
        else:
            assert path.read_bytes() == old, f"killed at {what}: the file changed"
        with results.open(path) as res:
            assert res.complete
        results.append_region_map(path, "appended", _RegionStub(), overwrite=True)  # tidies up
        assert _sidecars(path) == [], what


def test_resuming_a_complete_run_removes_a_stale_journal_and_says_nothing_of_it(tmp_path, capsys):
    path = tmp_path / "done.h5"
    with ResultsWriter(path, TINY.read_text(), "tiny_fixture") as writer:
        writer.complete()
    stale = S.Journal.acquire(path)  # what a kill after the final commit leaves
    stale.reset("0" * 32)
    stale.append({"op": "log", "lines": ["a line of the finished run"]})
    stale.release()
    before = path.read_bytes()
    # complete already: exit 1 only because this synthetic file has no design
    assert main(["run", str(TINY), "--resume", "--workers", "1", "--output", str(path)]) == 1
    out, err = capsys.readouterr()
    assert _sidecars(path) == [] and path.read_bytes() == before
    assert "already complete" in out and "journal" not in out + err and "error" not in err


# ---------------------------------------------------------------------------
# executors: stopping, and workers that die with their parent
# ---------------------------------------------------------------------------


def _stop_after(n: int):
    calls = []

    def check():
        calls.append(1)
        if len(calls) > n:
            raise RunInterrupted("stop", signal.SIGTERM)

    return check


def test_serial_executor_stops_between_units_when_stop_check_raises():
    executor = SerialExecutor()
    executor.stop_check = _stop_after(2)
    done = []
    with pytest.raises(RunInterrupted):
        executor.map_units(_selftest.sleep, [0.0] * 5, on_result=lambda i, r: done.append(i))
    assert done == [0, 1]


def test_a_stopped_pool_kills_its_units_in_flight_instead_of_waiting():
    start = time.monotonic()
    with pytest.raises(RunInterrupted):
        with ProcessExecutor(2) as executor:
            executor.stop_check = _stop_after(0)
            executor.map_units(_selftest.sleep, [60.0, 60.0, 60.0])
    assert time.monotonic() - start < 30


def test_workers_forked_while_a_journal_is_open_leave_its_lock_to_the_writer(tmp_path):
    # a forked worker that kept its copy of the journal's descriptor would hold the lock
    # after the writer released it: a resume would be refused while the workers live
    child = (
        "import json, sys\n"
        "from codesign.errors import ResultsError\n"
        "from codesign._runtime import selftest as _selftest\n"
        "from codesign.parallel import ProcessExecutor\n"
        "from codesign.results import _storage as S\n"
        "path = sys.argv[1]\n"
        "journal = S.Journal.acquire(path)\n"
        "with ProcessExecutor(2, start_method='fork') as ex:\n"
        "    ex.map_units(_selftest.sleep, [0.0, 0.0])\n"
        "    journal.release()\n"
        "    try:\n"
        "        S.Journal.acquire(path).release()\n"
        "        out = 'free'\n"
        "    except ResultsError as exc:\n"
        "        out = str(exc)\n"
        "print(json.dumps(out))\n"
    )
    proc = subprocess.run([sys.executable, "-c", child, str(tmp_path / "x.h5")], env=_env(),
                          capture_output=True, text=True, timeout=300)  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert json.loads(proc.stdout) == "free"


@pytest.mark.slow
def test_pool_workers_ignore_a_ctrl_c_to_the_process_group(tmp_path):
    child = (
        "import json, os, signal, time\n"
        "from codesign._runtime import selftest as _selftest\n"
        "from codesign.parallel import ProcessExecutor\n"
        "got = []\n"
        "signal.signal(signal.SIGINT, lambda *_: got.append(1))\n"
        "with ProcessExecutor(2) as ex:\n"
        "    first = {pid for _, pid in ex.map_units(_selftest.sleep, [0.5, 0.5])}\n"
        "    os.killpg(0, signal.SIGINT)\n"  # Ctrl-C: the whole process group
        "    time.sleep(0.5)\n"
        "    again = {pid for _, pid in ex.map_units(_selftest.sleep, [0.1] * 6)}\n"
        "print(json.dumps({'got': len(got), 'same': sorted(again) == sorted(again & first)}))\n"
    )
    proc = subprocess.run([sys.executable, "-c", child], env=_env(), capture_output=True,
                          text=True, timeout=300, start_new_session=True)  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]  # a worker killed by it breaks the pool
    assert json.loads(proc.stdout) == {"got": 1, "same": True}
    assert "KeyboardInterrupt" not in proc.stderr


def test_sigkill_of_a_pool_owner_leaves_no_worker_or_open_pipe(tmp_path):
    tag = uuid.uuid4().hex
    child = (
        "from codesign._runtime import selftest as _selftest\n"
        "from codesign.parallel import ProcessExecutor\n"
        "with ProcessExecutor(2) as ex:\n"
        "    ex.map_units(_selftest.sleep, [0.1, 0.1])\n"
        "    print('started', flush=True)\n"
        "    ex.map_units(_selftest.sleep, [600.0, 600.0])\n"
    )
    proc = subprocess.Popen([sys.executable, "-c", child], env=_env(**{H.TAG: tag}),
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            start_new_session=True)  # fmt: skip
    assert proc.stdout.readline().strip() == b"started"
    assert len(H.processes_tagged(tag)) >= 3  # the owner, its workers, the resource tracker
    proc.kill()
    proc.wait()
    _, closed = H._read_until_eof(proc.stdout, time.monotonic() + 15)  # `| tee` would return
    proc.stdout.close()
    assert closed, "a process of the killed run still holds its output pipe"
    assert H.processes_tagged(tag) == []


# ---------------------------------------------------------------------------
# the tiny study, killed by injection and by real signals
# ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def tiny_reference(tiny_results_file):
    return _tables(tiny_results_file)


@pytest.fixture(scope="module")
def tiny_calls(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("tiny-count")
    return {w: H.run_counted(ROOT, TINY, tmp, w)["labels"] for w in (1, 2)}


def _resume_tiny(path: Path) -> dict:
    assert main(["run", str(TINY), "--resume", "--workers", "1", "--quiet",
                 "--output", str(path)]) == 0  # fmt: skip
    assert _sidecars(path) == []
    return _tables(path)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("workers", "label", "occurrence"),
    [
        # python -m benchmarks kills runs 100 such kills, aimed at every writer method
        # (write_design, complete, ...) and uniformly; these two are the distinct kinds:
        (1, "write@append_feasibility", 0),  # a unit's record, torn half-way
        (2, "fsync@append_feasibility", 1),  # a commit, and the pool workers must die too
    ],
)
@pytest.mark.xdist_group("crash_tiny_study")
def test_the_tiny_study_killed_at_an_injected_write_resumes_identical(
    workers, label, occurrence, tiny_reference, tiny_calls, tmp_path
):
    at = _nth(tiny_calls[workers], label, occurrence)
    path = tmp_path / "killed.h5"
    outcome = H.kill_run(H.Kill("inject", workers, at=at), ROOT, TINY, path)
    assert outcome.returncode == 137, outcome  # (a periodic commit may shift the label)
    assert outcome.orphans == 0 and outcome.pipe_closed
    _assert_same(tiny_reference, _resume_tiny(path))


def _wait_for_units(path: Path, n: int, proc, timeout: float = 180.0) -> None:
    """Wait until ``n`` unit records are journalled (the run is solving)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        assert proc.poll() is None, "the run ended before it could be signalled"
        try:
            with h5py.File(path, "r") as f:
                run_id = f.attrs["run_id"]
            records = S.read_journal(path, run_id)
            if sum(r["op"] == "units" for r in records) >= n:
                return
        except (OSError, KeyError):
            pass
        time.sleep(0.1)
    raise AssertionError("no unit was stored in time")


@pytest.mark.slow
@pytest.mark.parametrize(  # SIGKILL is the benchmark's (and the injected deaths' above)
    ("signame", "workers"), [("SIGTERM", 1), ("SIGINT", 2)]
)
@pytest.mark.xdist_group("crash_tiny_study")
def test_a_signalled_run_stops_cleanly_leaves_no_process_and_resumes_identical(
    signame, workers, tiny_reference, tmp_path
):
    path, tag = tmp_path / "signalled.h5", uuid.uuid4().hex
    cmd = [sys.executable, "-m", "codesign", "run", str(TINY), "--workers", str(workers),
           "--quiet", "--output", str(path)]  # fmt: skip
    proc = subprocess.Popen(cmd, env=_env(**{H.TAG: tag}), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, start_new_session=True)  # fmt: skip
    try:
        _wait_for_units(path, 1, proc)
        signum = getattr(signal, signame)
        if signame == "SIGINT":
            os.killpg(proc.pid, signum)  # Ctrl-C: the whole process group
        else:
            proc.send_signal(signum)
        proc.wait(timeout=120)
        err, closed = H._read_until_eof(proc.stderr, time.monotonic() + 15)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        proc.stdout.close()
        proc.stderr.close()
    assert closed, "a process of the run still holds its stderr"
    assert H.processes_tagged(tag) == []
    # a clean stop: one line naming the signal and --resume, a committed file
    lines = err.decode().strip().splitlines()
    assert proc.returncode == 128 + signum, lines
    assert len(lines) == 1 and signame in lines[0] and "--resume" in lines[0], lines
    with results.open(path, warn=False) as res:
        assert res.status == "interrupted"
    assert _sidecars(path) == [], "a clean stop commits everything"
    _assert_same(tiny_reference, _resume_tiny(path))


def _catches(pid: int, signum: int) -> bool:
    """The process has a handler for ``signum`` (Linux: ``SigCgt`` of its ``/proc`` status)."""
    status = Path("/proc") / str(pid) / "status"
    for line in status.read_text().splitlines():
        if line.startswith("SigCgt:"):
            return bool(int(line.split()[1], 16) >> (signum - 1) & 1)
    return False


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="needs Linux /proc")
@pytest.mark.parametrize(("signame", "delay"), [("SIGTERM", 0.0), ("SIGINT", 0.3)])
@pytest.mark.xdist_group("crash_tiny_study")
def test_a_run_signalled_while_it_starts_up_stops_with_one_line_and_writes_nothing(
    signame, delay, tmp_path
):
    path, tag = tmp_path / "early.h5", uuid.uuid4().hex
    cmd = [sys.executable, "-m", "codesign", "run", str(TINY), "--workers", "1", "--quiet",
           "--output", str(path)]  # fmt: skip
    proc = subprocess.Popen(cmd, env=_env(**{H.TAG: tag}), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, start_new_session=True)  # fmt: skip
    signum = getattr(signal, signame)
    try:
        deadline = time.monotonic() + 60
        while not _catches(proc.pid, signal.SIGTERM):  # Python catches SIGINT from its start
            assert proc.poll() is None and time.monotonic() < deadline, "no handler installed"
            time.sleep(0.002)
        time.sleep(delay)  # the handlers come first: the imports and the load still run
        if signame == "SIGINT":
            os.killpg(proc.pid, signum)  # Ctrl-C: the whole process group
        else:
            proc.send_signal(signum)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    text = err.decode()
    lines = text.strip().splitlines()
    assert proc.returncode == 128 + signum, lines
    assert len(lines) == 1 and signame in lines[0] and "Traceback" not in text, lines
    assert H.processes_tagged(tag) == []
    # the handlers came before the imports and the study's load: the run stopped before
    # its file was created (handlers installed only by run_study would let it create it)
    assert "nothing was written" in lines[0], lines
    assert list(tmp_path.iterdir()) == [], "no results file, journal or temporary file"


@pytest.mark.slow
@pytest.mark.xdist_group("crash_tiny_study")
def test_a_stop_request_inside_ipopts_loop_drops_the_unit_and_resumes_identical(
    tiny_reference, tmp_path, monkeypatch
):
    # the request arrives at IPOPT's second iteration of the run's first solve, as a
    # signal handler would make it (codesign._runtime.signals): the solve must stop there, not
    # finish its unit, so the file holds no unit at all
    from codesign._runtime import interrupt as _interrupt
    from codesign.app import run_study
    from codesign.nlp import IterationGuard
    from codesign.study import load

    calls, original = [], IterationGuard.eval

    def eval_and_request(self, arg):
        calls.append(self.iteration)
        if len(calls) == 2:
            _interrupt.request(signal.SIGTERM)
        return original(self, arg)

    monkeypatch.setattr(IterationGuard, "eval", eval_and_request)
    path = tmp_path / "stopped.h5"
    try:
        with pytest.raises(RunInterrupted) as info:
            run_study(load(TINY), workers=1, output=path)
    finally:
        _interrupt.clear()
    assert info.value.signum == signal.SIGTERM and len(calls) == 2
    with results.open(path, warn=False) as res:
        assert res.status == "interrupted"
        view = res.feasibility
        tables = [] if view is None else list(view.tables.values())
        # rows are laid out up front; a stored unit would have filled its rows' statuses
        assert tables and all(np.all(np.asarray(t.status) == "") for t in tables)
    monkeypatch.undo()
    _assert_same(tiny_reference, _resume_tiny(path))
