"""Benchmark of codesign.kinematics: build time and numeric evaluation rates per topology.

Run with ``python -m benchmarks kinematics`` (or ``make bench``). Prints, for
every shipped topology, the time to build its :class:`Kinematics` (all CasADi
Functions) and how many numeric ``forward`` and ``mass_matrix`` evaluations per
second a single core achieves. Measures only; asserts nothing.

Import convention::

    import codesign as cds
"""

from __future__ import annotations

import time

import numpy as np

import gripper_topologies
from codesign.kinematics import Kinematics

__all__ = ["main"]


def _rate(call, q: np.ndarray, d: np.ndarray, min_time: float = 0.3) -> float:
    """Evaluations per second of ``call(q, d)`` over at least ``min_time`` [s]."""
    n, start = 0, time.perf_counter()
    while True:
        for _ in range(200):
            call(q, d)
        n += 200
        elapsed = time.perf_counter() - start
        if elapsed >= min_time:
            return n / elapsed


def main() -> None:
    """Print build time [ms] and forward / mass_matrix evaluations per second."""
    print(
        f"{'topology':<16}{'n_g':>4}{'k':>4}{'build [ms]':>12}{'forward [1/s]':>16}"
        f"{'mass_matrix [1/s]':>20}"
    )
    for name in gripper_topologies.available():
        topology = gripper_topologies.load(name)
        start = time.perf_counter()
        kin = Kinematics(topology)
        build_ms = 1e3 * (time.perf_counter() - start)
        q, d = np.array(topology.q_nominal), topology.dimension_nominal
        fw = _rate(kin.forward, q, d)
        mm = _rate(kin.mass_matrix, q, d)
        print(
            f"{name:<16}{topology.n_joints:>4}{topology.n_pads:>4}{build_ms:>12.1f}"
            f"{fw:>16.0f}{mm:>20.0f}"
        )


if __name__ == "__main__":
    main()
