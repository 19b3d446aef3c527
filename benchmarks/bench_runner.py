"""Study runner: wall time of ``make demo``'s study on 1 and 2 workers and on Dask.

``python -m benchmarks runner``. Runs ``studies/whole_arm_ellipse.toml`` three
times in one process, side by side: serial (1 worker), a 2-process local pool and
a 2-worker Dask ``LocalCluster`` (processes, one thread each), and prints wall
times, the parallel efficiency (serial / (2 × pool)) and the Dask overhead
(Dask / pool). Set ``CODESIGN_BENCH_STUDY`` to time another study.
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

from codesign import study
from codesign.app import run_study

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    """Time the three executors on the same study and print the comparison."""
    from dask.distributed import LocalCluster

    path = Path(os.environ.get("CODESIGN_BENCH_STUDY", ROOT / "studies" / "whole_arm_ellipse.toml"))
    s = study.load(path)
    times = {}
    with tempfile.TemporaryDirectory() as tmp:
        for label, kwargs in (("1 worker", {"workers": 1}), ("2 workers", {"workers": 2})):
            start = time.perf_counter()
            out = run_study(s, output=Path(tmp) / f"{label}.h5", **kwargs)
            times[label] = (time.perf_counter() - start, out.success)
        start = time.perf_counter()
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster:  # fmt: skip
            t_cluster = time.perf_counter() - start
            start = time.perf_counter()
            out = run_study(s, output=Path(tmp) / "dask.h5", scheduler=cluster)
            times["Dask, 2 workers"] = (time.perf_counter() - start, out.success)
    print(f"study {s.name}: {s.search.samples} samples, {s.gripper.n_cells} cells")
    for label, (t, ok) in times.items():
        print(f"  {label:16s} {t:8.1f} s   success {ok}")
    serial, pool, dask = (times[k][0] for k in ("1 worker", "2 workers", "Dask, 2 workers"))
    print(
        f"  parallel efficiency (2 workers): {serial / (2 * pool):.0%};"
        f" Dask / pool: {dask / pool:.2f} (cluster start-up {t_cluster:.1f} s not included)"
    )


if __name__ == "__main__":
    main()
