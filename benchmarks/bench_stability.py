"""Benchmark of codesign.stability: batched criterion and decay rate vs a Python loop.

Run with ``python -m benchmarks.bench_stability`` (or ``make bench``). It draws
10⁵ random systems with n = 5, times the vectorised :func:`criterion` and
:func:`decay_rate` (one thread, then one thread per core) and, side by side in
the same run, a plain Python loop calling the same functions once per system on
the first 2000 systems, extrapolated to a per-system rate. It prints systems per
second and the speed-up; it asserts nothing about time (CI never runs it).

Import convention::

    import codesign as cds
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable

import numpy as np

from codesign.stability import criterion, decay_rate

__all__ = ["main"]

N_SYSTEMS = 100_000
N_LOOP = 2_000
ORDER = 5


def random_systems(count: int, n: int, seed: int = 0) -> tuple[np.ndarray, ...]:
    """``count`` random grasp-like systems: SPD D, stiff asymmetric Kp, damping with skew part.

    The skew part of Kp has a per-system magnitude over three decades, so that
    the criterion certifies part of the systems and refuses the rest.
    """
    rng = np.random.default_rng(seed)

    def spd(shift: float) -> np.ndarray:
        A = rng.standard_normal((count, n, n))
        return A @ np.swapaxes(A, -1, -2) / n + shift * np.eye(n)

    def skew() -> np.ndarray:
        A = rng.standard_normal((count, n, n))
        return 0.5 * (A - np.swapaxes(A, -1, -2))

    skew_size = 10.0 ** rng.uniform(-2.0, 1.0, (count, 1, 1))
    D = spd(0.2)  # [kg]
    Kp = 1e4 * spd(0.5) + 10.0 * skew_size * skew()  # [N/m]
    Kd = spd(0.5) + 0.1 * skew()  # [N·s/m]
    return D, Kp, Kd


def best_time(fn: Callable[[], object], repeat: int = 2) -> float:
    """Least wall time of ``repeat`` calls [s]."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    """Measure and print the batched and looped rates of criterion and decay_rate."""
    D, Kp, Kd = random_systems(N_SYSTEMS, ORDER)
    cores = os.cpu_count() or 1
    print(
        f"{N_SYSTEMS} random systems, n = {ORDER}; loop over the first {N_LOOP} systems "
        f"(per-system rate extrapolated); {cores} cores; best of 2 runs"
    )
    batched = criterion(D, Kp, Kd)
    looped = [criterion(D[i], Kp[i], Kd[i]) for i in range(N_LOOP)]
    np.testing.assert_allclose(batched.margin[:N_LOOP], [c.margin for c in looped], rtol=1e-10)
    np.testing.assert_allclose(
        decay_rate(D[:N_LOOP], Kp[:N_LOOP], Kd[:N_LOOP]),
        [decay_rate(D[i], Kp[i], Kd[i]) for i in range(N_LOOP)],
        rtol=1e-10,
    )
    print(f"certified by the criterion: {np.mean(batched.certified):.1%} of the systems")
    print(f"{'function':<12} {'mode':<22} {'time [s]':>9} {'systems/s':>11} {'vs loop':>8}")
    for name, fn in (("criterion", criterion), ("decay_rate", decay_rate)):
        t_loop = best_time(lambda fn=fn: [fn(D[i], Kp[i], Kd[i]) for i in range(N_LOOP)])
        rate_loop = N_LOOP / t_loop
        print(f"{name:<12} {'python loop':<22} {t_loop:9.3f} {rate_loop:11.3g} {1.0:8.1f}")
        for workers in sorted({1, cores}):
            t = best_time(lambda fn=fn, w=workers: fn(D, Kp, Kd, workers=w))
            rate = N_SYSTEMS / t
            mode = f"batched, {workers} thread{'s' if workers > 1 else ''}"
            print(f"{name:<12} {mode:<22} {t:9.3f} {rate:11.3g} {rate / rate_loop:8.1f}")


if __name__ == "__main__":
    main()
