"""Benchmark of codesign.maps: gain-section throughput against a naive per-point loop.

Run with ``python -m benchmarks maps`` (or ``make bench``). On the whole-arm paper's
whole-arm example (``whole_arm_2r``, n = 5, an ellipse of 120 × 80 mm at
d* = (20, 170) mm) it times a 201 × 201 (kpas, kdas) section — criterion plus
eigenvalues at every point — with one and with two threads, and a naive loop
(``model.linearize`` at the point's gains, ``criterion``, ``numpy.linalg.eigvals``
per point) on a subset of the same grid; it checks that both agree and prints
points per second (target ≥ 5·10⁴). Measures and checks; asserts nothing.

Import convention::

    import codesign as cds
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

import gripper_topologies
from codesign.contact import HertzWalton
from codesign.maps import affine_gains, gain_section
from codesign.model import GraspModel, GraspPoint
from codesign.objects import Ellipse
from codesign.stability import criterion, decay_rate

__all__ = ["main"]

RESOLUTION = 201
NAIVE_POINTS = 400
TARGET = 5e4  # grid points per second


def ellipse_grasp(model: GraspModel) -> GraspPoint:
    """The whole-arm paper's example: pads on the 120 × 80 mm ellipse at the nominal q*.

    Each pad's contact is the ellipse point nearest to the pad centre (normal and
    curvature from the ellipse), put under the pad with a 0.5–0.8 mm overlap; the
    external wrench balances the object.
    """
    shape = Ellipse(a=0.12, b=0.08)
    q = np.concatenate([[0.02, 0.17, 0.0], model.topology.q_nominal])
    dims = model.topology.dimension_nominal
    pose = model.kinematics.pose(q_g=q[3:], dims=dims)
    boundary = shape.point_at(np.linspace(0.0, 1.0, 4000, endpoint=False)).in_world(q[:3])
    nearest = [
        int(np.argmin(np.linalg.norm(boundary.points - pose.pad_centres[:, i], axis=1)))
        for i in range(model.k)
    ]
    geometry = model.place_object_contacts(
        q, dims, [8e-4, 5e-4], boundary.normals[nearest], boundary.curvature[nearest]
    )
    point = GraspPoint(
        q=q,
        dims=dims,
        gains=np.zeros(4),
        geometry=geometry,
        slopes=np.array([0.1, -0.05]),
        mass=0.6,
        inertia=2.5e-3,
        gravity=np.array([0.0, -9.81]),
    )
    return replace(point, wrench=-model.equilibrium(point).object_residual)


def _naive(model, point, cells, values):
    """Per-point loop: AD linearisation at the gains, criterion, eigenvalues."""
    margin, sigma = [], []
    for i, j in cells:
        gains = np.array(point.gains)
        gains[1], gains[3] = values[0][i], values[1][j]
        lin = model.linearize(replace(point, gains=gains))
        margin.append(criterion(lin.D, lin.Kp, lin.Kd).margin)
        sigma.append(-np.max(np.linalg.eigvals(lin.A).real))
    return np.array(margin), np.array(sigma)


def main() -> None:
    """Print section throughput [points/s] for the vectorised map and the naive loop."""
    law = HertzWalton(G=0.5e6, nu=0.47, mu=0.8, b_n=100.0, b_t=100.0)
    model = GraspModel(gripper_topologies.load("whole_arm_2r"), law)
    point = ellipse_grasp(model)
    aff = affine_gains(model, point)
    kpas0 = -0.5 * (aff.Kp0[4, 3] - aff.Kp0[3, 4])  # cancels the contact skew part
    point = replace(point, gains=np.array([2000.0, kpas0, 100.0, 0.0]))
    ranges = ((kpas0 - 1500.0, kpas0 + 1500.0), (-150.0, 150.0))
    n_points = RESOLUTION**2
    print(f"whole_arm_2r (n = {model.n}), {RESOLUTION} x {RESOLUTION} (kpas, kdas) section")

    # ---- vectorised map (robustness sweeps reduced to the minimum) ----
    rates = {}
    for workers in (1, 2):
        start = time.perf_counter()
        gmap = gain_section(
            model, point, ranges=ranges, resolution=RESOLUTION, robust_resolution=2, workers=workers
        )
        elapsed = time.perf_counter() - start
        rates[workers] = n_points / elapsed
        print(
            f"  map, workers={workers}: {elapsed:6.2f} s  {rates[workers]:10.0f} points/s"
            f"  (target {TARGET:.0e}: {'met' if rates[workers] >= TARGET else 'NOT met'})"
        )
    print(f"  certified {gmap.certified.mean():.3f}, exactly stable {gmap.stable.mean():.3f}")

    # ---- where the time goes: the two batched calls on the full stacks ----
    g = np.broadcast_to(np.array(point.gains), (RESOLUTION, RESOLUTION, 4)).copy()
    g[..., 1], g[..., 3] = np.meshgrid(*gmap.values, indexing="ij")
    Kp, Kd = aff.matrices(g)
    start = time.perf_counter()
    criterion(aff.D, Kp, Kd)
    t_crit = time.perf_counter() - start
    start = time.perf_counter()
    decay_rate(aff.D, Kp, Kd)
    t_eig = time.perf_counter() - start
    print(
        f"  full stacks, workers=1: criterion {n_points / t_crit:10.0f} points/s, "
        f"eigenvalues {n_points / t_eig:10.0f} points/s"
    )

    # ---- default settings (with the fine robustness sweeps) ----
    start = time.perf_counter()
    gain_section(model, point, ranges=ranges, resolution=RESOLUTION)
    print(
        f"  map with default robustness sweeps (2 x 2 x 1001): {time.perf_counter() - start:6.2f} s"
    )

    # ---- naive loop on a subset of the same grid ----
    rng = np.random.default_rng(0)
    cells = list(
        zip(
            rng.integers(0, RESOLUTION, NAIVE_POINTS),
            rng.integers(0, RESOLUTION, NAIVE_POINTS),
            strict=True,
        )
    )
    start = time.perf_counter()
    margin, sigma = _naive(model, point, cells, gmap.values)
    naive = NAIVE_POINTS / (time.perf_counter() - start)
    print(
        f"  naive loop ({NAIVE_POINTS} points): {naive:10.0f} points/s; "
        f"speed-up x{rates[1] / naive:.0f} (1 thread), x{rates[2] / naive:.0f} (2 threads)"
    )
    idx = tuple(np.array(cells).T)
    finite = np.isfinite(margin)
    dm = np.max(np.abs(gmap.margin[idx][finite] - margin[finite]), initial=0.0)
    ds = np.max(np.abs(gmap.decay_rate[idx] - sigma) / np.maximum(np.abs(sigma), 1.0))
    same = np.array_equal(np.isfinite(gmap.margin[idx]), finite)
    print(
        f"  agreement on the subset: max |dm| = {dm:.2e}, max rel |dsigma| = {ds:.2e}, "
        f"same -inf pattern: {same}"
    )


if __name__ == "__main__":
    main()
