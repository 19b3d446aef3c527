"""Grasp model: build time per topology and numeric ``linearize`` evaluations per second.

``python -m benchmarks model``. The model's CasADi Functions are built once per
(topology, contact law, controller); ``linearize`` then evaluates D, Kp, Kd and A
numerically at a grasp. Both are measured here for every topology, side by side
in one run, together with the raw ``linearization`` Function call (no Python
wrapping) to show the wrapper's overhead.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

import gripper_topologies
from codesign.contact import rubber_like
from codesign.model import GraspModel

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from problems import random_grasp


def main() -> None:
    """Print build time and evaluation rates per topology."""
    law = rubber_like()
    print(f"{'topology':16s} {'n':>3s} {'build [s]':>10s} {'linearize/s':>12s} {'raw call/s':>11s}")
    for name in gripper_topologies.available():
        topology = gripper_topologies.load(name)
        start = time.perf_counter()
        model = GraspModel(topology, law, "scalar")
        build = time.perf_counter() - start
        point = random_grasp(model, np.random.default_rng(0))
        reps = 300
        start = time.perf_counter()
        for _ in range(reps):
            model.linearize(point)
        rate = reps / (time.perf_counter() - start)
        inputs = model._inputs(point, tau_star=model.balanced_tau(point))
        start = time.perf_counter()
        for _ in range(reps):
            model.linearization(**inputs)
        raw = reps / (time.perf_counter() - start)
        print(f"{name:16s} {model.n:3d} {build:10.3f} {rate:12.0f} {raw:11.0f}")


if __name__ == "__main__":
    main()
