"""Study runner: wall time of ``make demo``'s study on 1 and 2 workers and on Dask.

``python -m benchmarks runner``. Times ``studies/whole_arm_ellipse.toml`` side by
side in one run:

- the command a user runs, ``codesign run STUDY --workers N`` (a new process each
  time, its start-up and exit included), on 1 and 2 workers, alternately,
  ``ROUNDS`` times; prints each time, the best and the median of each, and the
  whole-run parallel efficiency ``serial / (2 × pool)`` of both;
- then, in this process, the same study on a 2-process pool and on a 2-worker
  Dask ``LocalCluster`` (processes, one thread each, started with
  ``preload=["codesign.synthesis"]`` as ``dask worker --preload codesign.synthesis``
  would), and the Dask overhead (Dask / pool; the cluster's start-up, imports
  included, is not counted); the Dask run is timed twice on the same cluster: the
  first builds the study's solvers in every worker, the second finds them built.

Set ``CODESIGN_BENCH_STUDY`` to time another study. Measures; asserts nothing.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from codesign import study
from codesign.app import run_study

ROOT = Path(__file__).resolve().parents[1]
ROUNDS = 4
"""Alternating rounds of the command on 1 and 2 workers."""


def _command(path: Path, workers: int, output: Path) -> float:
    """Wall time [s] of ``codesign run`` on ``workers`` (fails loudly if the run fails)."""
    output.unlink(missing_ok=True)
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "codesign", "run", "-q", str(path), "--workers",
                    str(workers), "--output", str(output)], check=True)  # fmt: skip
    return time.perf_counter() - start


def main() -> None:
    """Time the command on 1 and 2 workers, then the pool against Dask, and print them."""
    from dask.distributed import LocalCluster

    path = Path(os.environ.get("CODESIGN_BENCH_STUDY", ROOT / "studies" / "whole_arm_ellipse.toml"))
    s = study.load(path)
    print(f"study {s.name}: {s.search.samples} samples, {s.gripper.n_cells} cells")
    walls: dict[int, list[float]] = {1: [], 2: []}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(ROUNDS):
            for workers in (1, 2) if r % 2 == 0 else (2, 1):
                walls[workers].append(_command(path, workers, Path(tmp) / f"{workers}.h5"))
        print(f"  codesign run, {ROUNDS} alternating rounds (wall, start-up and exit included):")
        for workers, ts in walls.items():
            print(f"    {workers} worker(s): " + ", ".join(f"{t:.2f}" for t in ts)
                  + f" s; best {min(ts):.2f}, median {statistics.median(ts):.2f}")  # fmt: skip
        best = min(walls[1]) / (2 * min(walls[2]))
        median = statistics.median(walls[1]) / (2 * statistics.median(walls[2]))
        print(f"  whole-run parallel efficiency (2 workers): best {best:.0%}, median {median:.0%}")

        start = time.perf_counter()
        pool = run_study(s, output=Path(tmp) / "pool.h5", workers=2)
        t_pool = time.perf_counter() - start
        start = time.perf_counter()
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                          dashboard_address=None,
                          preload=["codesign.synthesis"]) as cluster:  # fmt: skip
            t_cluster = time.perf_counter() - start
            t_dask = []
            for name in ("dask.h5", "dask-again.h5"):
                start = time.perf_counter()
                dask = run_study(s, output=Path(tmp) / name, scheduler=cluster)
                t_dask.append(time.perf_counter() - start)
    print(f"  in this process: pool {t_pool:.2f} s (success {pool.success}); "
          f"Dask {t_dask[0]:.2f} s (success {dask.success}), again on the same cluster "
          f"{t_dask[1]:.2f} s")  # fmt: skip
    print(
        f"  Dask / pool: {t_dask[0] / t_pool:.2f}, again {t_dask[1] / t_pool:.2f} "
        f"(cluster start-up {t_cluster:.1f} s not included)"
    )


if __name__ == "__main__":
    main()
