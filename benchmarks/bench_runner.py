"""Study runner: wall time of ``make demo``'s study on 1 and 2 workers and on Dask.

``python -m benchmarks runner``. Times the command a user runs,
``codesign run STUDY`` (a new process each time, its start-up and exit
included), side by side in one run, ``ROUNDS`` rounds in alternating order of

- ``--workers 1`` (serial) and ``--workers 2`` (the local pool),
- ``--scheduler ADDRESS`` on a Dask cluster started for the benchmark as a user
  would start one: ``dask scheduler`` and ``dask worker --nworkers 2 --nthreads 1
  --preload codesign.synthesis``, processes of their own (its start-up is not
  counted; one untimed run first lets its workers build the study's solvers,
  which they keep, as between the runs of a study); the cluster's processes are
  stopped (SIGSTOP) while the other runs are timed, so that their idle
  heartbeats do not share the cores with them, and idle :data:`SETTLE` seconds
  after they are continued;

and prints each time, the best and the median of each, the whole-run parallel
efficiency ``serial / (2 × pool)`` and the Dask overhead ``Dask / pool`` of both.

Set ``CODESIGN_BENCH_STUDY`` to time another study. Measures; asserts nothing.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from codesign import study

ROOT = Path(__file__).resolve().parents[1]
ROUNDS = 4
"""Alternating rounds of the commands."""

SETTLE = 2.0
"""Seconds the resumed Dask cluster idles before it is timed [s]."""


def _command(path: Path, where: list[str], output: Path) -> float:
    """Wall time [s] of ``codesign run`` with ``where`` (fails loudly if the run fails)."""
    output.unlink(missing_ok=True)
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "codesign", "run", "-q", str(path), *where,
                    "--output", str(output)], check=True)  # fmt: skip
    return time.perf_counter() - start


@contextlib.contextmanager
def _dask_cluster(folder: Path):
    """Start ``dask scheduler`` and two one-thread workers.

    Yields the scheduler's address and ``pause(stopped)``, which stops or
    continues every process of the cluster.
    """
    file = folder / "scheduler.json"
    scheduler = subprocess.Popen(
        [sys.executable, "-m", "distributed.cli.dask_scheduler", "--scheduler-file", str(file),
         "--no-dashboard", "--host", "127.0.0.1"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
    )  # fmt: skip
    workers = None
    try:
        while not file.exists() or not file.read_text().strip():
            if scheduler.poll() is not None:
                raise RuntimeError("dask scheduler exited at start")
            time.sleep(0.1)
        workers = subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_worker", "--scheduler-file", str(file),
             "--nworkers", "2", "--nthreads", "1", "--preload", "codesign.synthesis",
             "--no-dashboard"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
        )  # fmt: skip

        def pause(stopped: bool) -> None:
            for process in (workers, scheduler):  # each leads a process group
                os.killpg(process.pid, signal.SIGSTOP if stopped else signal.SIGCONT)

        yield json.loads(file.read_text())["address"], pause
    finally:
        for process in (workers, scheduler):
            if process is not None:
                os.killpg(process.pid, signal.SIGCONT)
                process.terminate()
                process.wait(timeout=30)


def main() -> None:
    """Time the command serially, on the pool and on Dask, alternately, and print them."""
    path = Path(os.environ.get("CODESIGN_BENCH_STUDY", ROOT / "studies" / "whole_arm_ellipse.toml"))
    s = study.load(path)
    print(f"study {s.name}: {s.search.samples} samples, {s.gripper.n_cells} cells")
    with tempfile.TemporaryDirectory() as tmp, _dask_cluster(Path(tmp)) as (address, pause):
        out = Path(tmp) / "run.h5"
        kinds = {"1 worker": ["--workers", "1"], "2 workers": ["--workers", "2"],
                 "Dask, 2 workers": ["--scheduler", address]}  # fmt: skip
        _command(path, kinds["Dask, 2 workers"], out)  # the workers build the solvers
        walls: dict[str, list[float]] = {kind: [] for kind in kinds}
        for r in range(ROUNDS):
            for kind in kinds if r % 2 == 0 else reversed(kinds):
                dask = kind.startswith("Dask")
                pause(not dask)
                if dask:
                    time.sleep(SETTLE)  # resumed: heartbeats catch up, as on an idle cluster
                walls[kind].append(_command(path, kinds[kind], out))
    print(f"  codesign run, {ROUNDS} alternating rounds (wall, start-up and exit included):")
    for kind, ts in walls.items():
        print(f"    {kind}: " + ", ".join(f"{t:.2f}" for t in ts)
              + f" s; best {min(ts):.2f}, median {statistics.median(ts):.2f}")  # fmt: skip
    serial, pool, dask = walls.values()
    print(f"  whole-run parallel efficiency (2 workers): best {min(serial) / (2 * min(pool)):.0%}, "
          f"median {statistics.median(serial) / (2 * statistics.median(pool)):.0%}")  # fmt: skip
    print(f"  Dask / pool: best {min(dask) / min(pool):.2f}, "
          f"median {statistics.median(dask) / statistics.median(pool):.2f}")  # fmt: skip


if __name__ == "__main__":
    main()
