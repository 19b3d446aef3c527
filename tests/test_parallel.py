"""Tests of codesign.parallel: serial, process-pool and Dask executors agree.

The work units solve min_x (x − p)² + x⁴ with an IPOPT ``nlpsol`` built once per
worker process by ``setup``; the answer is checked against the real root of the
stationarity cubic 2x³ + x − p = 0 (numpy.roots), and every executor must return
bit-identical results in unit order. The toy functions live in
``codesign._runtime.selftest`` so that any worker can import them,
whatever pytest's import mode; one test checks separately that a function from a
module the parent put on ``sys.path`` also runs on spawned workers.

Import convention::

    import codesign as cds
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from codesign._runtime import selftest as _selftest
from codesign.errors import RunInterrupted
from codesign.parallel import (
    START_METHODS,
    DaskExecutor,
    Executor,
    ProcessExecutor,
    SerialExecutor,
    SetupError,
    UnitError,
    make_executor,
    process_state,
)

UNITS = [-1.5, -0.3, 0.0, 0.2, 0.5, 1.0, 2.0, 3.5]
TOL = 1e-10  # setup_args of the agreement tests
PROBE_MODULE = "_codesign_parallel_probe"


def _solve_all(executor: Executor, units=UNITS, tol=TOL):
    return executor.map_units(_selftest.unit, units, setup=_selftest.setup, setup_args=(tol,))


def _stationary_point(p: float) -> float:
    """The real root of d/dx[(x − p)² + x⁴] / 2 = 2x³ + x − p (unique: 6x² + 1 > 0)."""
    roots = np.roots([2.0, 0.0, 1.0, -p])
    return float(roots[np.argmin(np.abs(roots.imag))].real)


@pytest.fixture(scope="module", params=["auto", "spawn"])
def pool(request, tmp_path_factory):
    """A 2-process pool started after a probe module's folder was put on sys.path.

    ``auto`` forks where this process runs one thread (as pytest's workers do), else spawns.
    """
    folder = tmp_path_factory.mktemp("probe")
    (folder / f"{PROBE_MODULE}.py").write_text(
        textwrap.dedent(
            """
            import os

            def probe(state, unit):
                return unit + 1, os.getpid()
            """
        )
    )
    sys.path.insert(0, str(folder))
    try:
        with ProcessExecutor(2, start_method=request.param) as executor:
            yield executor
    finally:
        sys.path.remove(str(folder))
        sys.modules.pop(PROBE_MODULE, None)


@pytest.fixture(scope="module")
def cluster():
    """A real Dask LocalCluster: two single-threaded worker processes."""
    distributed = pytest.importorskip("distributed", reason="needs codesign[distributed]")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as local_cluster:
        yield local_cluster


# ---- the unit itself ---------------------------------------------------------------


def test_selftest_solve_matches_real_root_of_stationarity_cubic():
    results = _solve_all(SerialExecutor())
    expected = np.array([_stationary_point(p) for p in UNITS])
    x = np.array([r.x for r in results])
    np.testing.assert_allclose(x, expected, atol=1e-8)
    np.testing.assert_allclose([r.f for r in results], (x - UNITS) ** 2 + x**4, atol=1e-14)
    assert all(r.success for r in results)


# ---- serial ------------------------------------------------------------------------


def test_serial_executor_runs_in_this_process_and_builds_state_once():
    executor = make_executor(workers=1)
    assert isinstance(executor, SerialExecutor)
    assert executor.n_workers == 1
    first = _solve_all(executor, tol=1.5e-10)
    second = _solve_all(executor, tol=1.5e-10)
    assert {r.pid for r in first + second} == {os.getpid()}
    assert {r.builds for r in first + second} == {1}


def test_on_result_exception_propagates_unchanged_and_stops_the_run():
    calls = []

    def on_result(index, result):
        calls.append(index)
        raise KeyError("writer failed")

    with pytest.raises(KeyError, match="writer failed"):
        SerialExecutor().map_units(_selftest.sleep, [0.0, 0.0, 0.0], on_result=on_result)
    assert calls == [0]


def test_empty_units_give_an_empty_list():
    assert SerialExecutor().map_units(_selftest.unit, [], setup=_selftest.setup) == []


# ---- process pool ------------------------------------------------------------------


def test_pool_gives_bit_identical_results_to_serial(pool):
    assert isinstance(pool, ProcessExecutor)
    assert pool.n_workers == 2
    serial = _solve_all(SerialExecutor())
    pooled = _solve_all(pool)
    np.testing.assert_array_equal([r.x for r in pooled], [r.x for r in serial])
    np.testing.assert_array_equal([r.f for r in pooled], [r.f for r in serial])
    assert [r.p for r in pooled] == UNITS
    assert os.getpid() not in {r.pid for r in pooled}


def test_pool_builds_state_at_most_once_per_worker_process(pool):
    units = list(np.linspace(-2.0, 2.0, 24))
    results = _solve_all(pool, units, tol=2e-10) + _solve_all(pool, units, tol=2e-10)
    pids = {r.pid for r in results}
    assert 1 <= len(pids) <= 2
    assert os.getpid() not in pids
    # builds counts setup runs for these args in the unit's process when it ran:
    # a rebuild per task (or per call) would show 2, 3, ... here.
    assert {r.builds for r in results} == {1}


def test_pool_returns_results_in_unit_order_and_calls_on_result_once_per_unit(pool):
    units = [0.5, 0.0, 0.0, 0.0, 0.0]  # unit 0 sleeps; the other worker finishes 1-4 first
    seen = []
    results = pool.map_units(_selftest.sleep, units, on_result=lambda i, r: seen.append((i, r)))
    assert [seconds for seconds, _ in results] == units
    order = [i for i, _ in seen]
    assert sorted(order) == list(range(len(units)))
    assert order.index(0) > 0, f"completion order {order} should not start with the slow unit"
    assert all(result == results[i] for i, result in seen)


def test_pool_workers_see_the_parent_sys_path(pool):
    import _codesign_parallel_probe as probe

    results = pool.map_units(probe.probe, [1, 2, 3])
    assert [value for value, _ in results] == [2, 3, 4]
    assert os.getpid() not in {pid for _, pid in results}


_START_PROBE = textwrap.dedent(
    """
    import json, os, signal, threading
    from codesign._runtime import interrupt as _interrupt
    from codesign._runtime import selftest as _selftest
    from codesign.parallel import ProcessExecutor, process_state

    def probe(state, unit):
        return [os.getpid(), state.pid, signal.getsignal(signal.SIGTERM) == signal.SIG_DFL,
                _interrupt.requested()]

    signal.signal(signal.SIGTERM, lambda *_: None)  # the parent's own stop handling
    _interrupt.request(signal.SIGTERM)
    process_state(_selftest.setup, 1e-9)  # the state, built before the workers start
    out = {"parent": os.getpid()}
    with ProcessExecutor(2) as ex:
        ex.start()
        out["method"] = ex.start_method
        out["rows"] = ex.map_units(probe, [0, 1, 2, 3], setup=_selftest.setup, setup_args=(1e-9,))
        solved = ex.map_units(_selftest.unit, [0.5], setup=_selftest.setup, setup_args=(1e-9,))
        out["x"] = solved[0].x
    done = threading.Event()
    other = threading.Thread(target=done.wait)
    other.start()
    with ProcessExecutor(2) as ex:
        ex.start()
        out["beside_a_thread"] = ex.start_method
    done.set()
    other.join()
    print(json.dumps(out))
    """
)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="fork is used on Linux only")
def test_a_single_threaded_parent_forks_workers_that_reuse_its_state_without_its_stop_handling():
    proc = subprocess.run([sys.executable, "-c", _START_PROBE], capture_output=True, text=True,
                          timeout=300)  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]
    out = json.loads(proc.stdout)
    assert out["method"] == "fork" and out["beside_a_thread"] == "spawn"
    parent = out["parent"]
    for pid, built_in, sigterm_default, stop_requested in out["rows"]:
        assert pid != parent and built_in == parent  # inherited, not rebuilt
        assert sigterm_default and not stop_requested
    assert out["x"] == pytest.approx(_stationary_point(0.5), abs=1e-8)


def test_spawned_workers_build_their_own_state():
    process_state(_selftest.setup, 4e-10)
    with ProcessExecutor(2, start_method="spawn") as executor:
        executor.start()
        assert executor.start_method == "spawn"
        results = _solve_all(executor, tol=4e-10)
    assert os.getpid() not in {r.built_in for r in results}
    assert all(r.built_in == r.pid for r in results)


def test_process_executor_rejects_an_unknown_start_method():
    with pytest.raises(ValueError, match="start_method must be one of"):
        ProcessExecutor(2, start_method="forkserver")
    assert START_METHODS == ("auto", "fork", "spawn")


@pytest.mark.parametrize("kind", ["serial", "pool"])
def test_exception_in_a_unit_is_raised_in_the_parent_naming_the_unit(kind, pool):
    executor = SerialExecutor() if kind == "serial" else pool
    units = [0.0, 1.0, math.nan, 2.0]
    with pytest.raises(UnitError, match=r"unit 2 of 4 \(nan\).*p must be finite") as info:
        _solve_all(executor, units)
    assert info.value.index == 2
    assert math.isnan(info.value.unit)
    assert isinstance(info.value.__cause__, ValueError)
    np.testing.assert_allclose(_solve_all(executor, [0.5])[0].x, _stationary_point(0.5), atol=1e-8)


@pytest.mark.parametrize("kind", ["serial", "pool"])
def test_setup_failure_is_a_setup_error_naming_the_first_unit(kind, pool):
    executor = SerialExecutor() if kind == "serial" else pool
    with pytest.raises(UnitError, match=r"unit \d of 3.*SetupError.*tol must be > 0") as info:
        _solve_all(executor, [0.0, 1.0, 2.0], tol=-1.0)
    assert isinstance(info.value.__cause__, SetupError)


# ---- arguments ---------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"workers": 0}, "workers must be >= 1, got 0"),
        ({"workers": -3}, "workers must be >= 1, got -3"),
        ({"workers": 2.0}, "workers must be an integer"),
        ({"workers": True}, "workers must be an integer"),
        ({"workers": "2"}, "workers must be an integer"),
        ({"workers": 2, "scheduler": "tcp://localhost:8786"}, "not both"),
        ({"scheduler": "localhost:8786"}, "scheme"),
        ({"scheduler": "http://localhost:8786"}, "scheme"),
        ({"scheduler": "tcp://localhost"}, "no port"),
        ({"scheduler": "tcp://:8786"}, "no host"),
        ({"scheduler": "tcp://localhost:99999"}, "scheduler must be an address"),
        ({"scheduler": "tcp://localhost:port"}, "scheduler must be an address"),
        ({"scheduler": "tcp://localhost:8786/x"}, "path"),
        ({"scheduler": 8786}, "scheduler must be an address"),
    ],
)
def test_make_executor_rejects_bad_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        make_executor(**kwargs)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"fn": lambda state, unit: unit}, "fn must be picklable"),
        ({"fn": "solve"}, "fn must be callable"),
        ({"setup": "build"}, "setup must be callable"),
        ({"setup_args": [1e-10]}, "setup_args must be a tuple, got list"),
        ({"setup_args": (lambda: 1,)}, r"\(setup, setup_args\) must be picklable"),
        ({"on_result": 3}, "on_result must be callable"),
    ],
)
def test_map_units_rejects_uncallable_or_unpicklable_arguments(kwargs, match):
    call = {"fn": _selftest.unit, "setup": _selftest.setup, "setup_args": (TOL,)} | kwargs
    fn = call.pop("fn")
    with pytest.raises(ValueError, match=match):
        SerialExecutor().map_units(fn, [0.0], **call)


def test_make_executor_defaults_to_all_available_cores():
    with make_executor() as executor:
        assert executor.n_workers == len(os.sched_getaffinity(0))
        assert isinstance(executor, SerialExecutor if executor.n_workers == 1 else ProcessExecutor)


def test_closed_executor_refuses_work():
    executor = make_executor(workers=2)
    executor.close()
    executor.close()  # idempotent
    with pytest.raises(RuntimeError, match="closed"):
        _solve_all(executor)


# ---- Dask --------------------------------------------------------------------------


@pytest.mark.slow
def test_dask_local_cluster_gives_bit_identical_results_building_state_once(cluster):
    serial = _solve_all(SerialExecutor())
    seen = []
    with make_executor(scheduler=cluster) as executor:
        assert isinstance(executor, DaskExecutor)
        assert executor.n_workers == 2
        units = UNITS * 3
        results = executor.map_units(
            _selftest.unit,
            units,
            setup=_selftest.setup,
            setup_args=(3e-10,),
            on_result=lambda i, r: seen.append(i),
        )
        again = executor.map_units(
            _selftest.unit, units, setup=_selftest.setup, setup_args=(3e-10,)
        )
    np.testing.assert_array_equal([r.x for r in results], [r.x for r in serial] * 3)
    assert [r.p for r in results] == units
    assert sorted(seen) == list(range(len(units)))
    pids = {r.pid for r in results + again}
    assert 1 <= len(pids) <= 2
    assert os.getpid() not in pids
    assert {r.builds for r in results + again} == {1}


@pytest.mark.slow
def test_dask_workers_keep_work_arrays_on_the_heap_despite_the_nannys_trim_setting(cluster):
    from distributed import Client

    with Client(cluster) as client:
        nanny_setting = set(client.run(os.environ.get, "MALLOC_TRIM_THRESHOLD_").values())
        with make_executor(scheduler=client) as executor:
            rows = executor.map_units(_selftest.mapped, [4, 4, 4, 4])
    assert nanny_setting == {"65536"}  # Dask's default: every 4 MiB array mapped anew
    assert not any(was_mapped for was_mapped, _ in rows)  # from the heap instead


@pytest.mark.slow
def test_dask_by_address_names_the_failed_unit_and_leaves_a_given_client_open(cluster):
    from distributed import Client

    with make_executor(scheduler=cluster.scheduler_address) as executor:
        with pytest.raises(UnitError, match=r"unit 2 of 4 \(nan\).*p must be finite") as info:
            _solve_all(executor, [0.0, 1.0, math.nan, 2.0])
        assert isinstance(info.value.__cause__, ValueError)
        order = []
        executor.map_units(
            _selftest.sleep, [0.5, 0.0, 0.0, 0.0], on_result=lambda i, r: order.append(i)
        )
        assert order.index(0) > 0
    with Client(cluster) as client:
        with make_executor(scheduler=client) as executor:
            assert _solve_all(executor, [0.5])[0].p == 0.5
        assert client.submit(sum, [1, 2]).result() == 3


def _interrupted_unit(state, unit):
    raise RunInterrupted("solve stopped on SIGINT", 2)


def test_serial_executor_lets_a_stop_request_through_unwrapped():
    # a stop request that reached a unit's solver is the run's, not a failure of the unit
    with SerialExecutor() as executor, pytest.raises(RunInterrupted) as info:
        executor.map_units(_interrupted_unit, [1, 2])
    assert info.value.signum == 2 and not isinstance(info.value, UnitError)
