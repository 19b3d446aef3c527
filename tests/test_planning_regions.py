"""Tests of codesign.planning.grasp_region_map (Bloss's (1993) grasp regions), independently
checked.

The references are built here: the feasible cells are re-solved from contacts
sampled in this file (force distribution by :mod:`codesign.forces`, the NLP
called directly) and re-verified with numpy eigenvalues of the model's
linearisation and the numeric criterion; the regions are checked against a
breadth-first flood fill on the torus written here; the parallel jaw's geometry
gives a closed-form necessary condition (mirror-symmetric contacts).
"""

from __future__ import annotations

import math
from collections import deque

import h5py
import numpy as np
import pytest
from scipy.optimize import least_squares

import gripper_topologies
from codesign import results
from codesign.contact import HertzWalton
from codesign.errors import ResultsError
from codesign.forces import contact_loading, distribute_forces
from codesign.model import ContactGeometry, GraspModel
from codesign.nlp import Combination, GraspProblem, NLPOptions, build_nlp
from codesign.objects import Circle
from codesign.planning import GraspRegionMap, grasp_region_map
from codesign.scenario import ObjectScenario
from codesign.stability import criterion

SAMPLES = 12
RADIUS = 0.04  # apple [m] (studies/plan_parallel_jaw.toml)
POSE = (0.0, 0.12, 0.0)  # [m, m, rad]
FREE = ("palm_x", "palm_y")
GAINS = ([0.0, -1e4, 0.0, -100.0], [1e4, 1e4, 100.0, 100.0])


def _problem(topology="parallel_jaw"):
    topo = gripper_topologies.load(topology)
    law = HertzWalton(G=1e6, nu=0.45, mu=0.6, b_n=50.0, b_t=50.0)
    model = GraspModel(topo, law, "scalar")
    return GraspProblem(model, f_min=1.0, f_max=20.0, gain_lower=GAINS[0], gain_upper=GAINS[1],
                        friction_margin=0.8, clearance=0.005)  # fmt: skip


def _nlp(problem):
    options = NLPOptions(stability="criterion", objective="max_margin", omega0=900.0,
                         ipopt=(("max_iter", 500),))  # fmt: skip
    return build_nlp(problem, options)


@pytest.fixture(scope="module")
def case():
    problem = _problem()
    nlp = _nlp(problem)
    scenario = ObjectScenario.from_shape("apple", Circle(RADIUS), POSE, density=850.0,
                                         thickness=0.0533, gravity=(0.0, -9.81))  # fmt: skip
    topo = problem.model.topology
    dims = topo.dimension_vector(palm_x=0.0, palm_y=0.02, finger_length=0.1, tip_radius=0.012)
    gmap = grasp_region_map(nlp, scenario, dims, free=FREE, samples=SAMPLES)
    return problem, nlp, scenario, dims, gmap


def _bounds(topo, dims):
    lo, hi = np.array(dims, float), np.array(dims, float)
    for name in FREE:
        i = topo.dimension_index(name)
        lo[i], hi[i] = topo.dimension_lower[i], topo.dimension_upper[i]
    return lo, hi


def _start(model, targets, lo, hi):
    """Joints and palm that put the pad centres on ``targets`` (least squares, from rest)."""
    topo = model.topology
    ib = [topo.dimension_index(name) for name in FREE]

    def residual(z):
        d = lo.copy()
        d[ib] = z[2:]
        pads = np.array(model.kinematics.forward(q_g=z[:2], dims=d)["pad_centres"]).T
        return (pads - targets).ravel()

    z0 = np.concatenate([0.5 * (topo.joint_lower + topo.joint_upper), 0.5 * (lo + hi)[ib]])
    z_lo, z_hi = (
        np.concatenate([topo.joint_lower, lo[ib]]),
        np.concatenate([topo.joint_upper, hi[ib]]),
    )
    sol = least_squares(residual, z0, bounds=(z_lo, z_hi), xtol=1e-14, ftol=1e-14)
    assert np.max(np.abs(sol.fun)) < 1e-7, "the reference cannot place the pads"
    d = lo.copy()
    d[ib] = sol.x[2:]
    return sol.x[:2], d


def _flood_fill(mask):
    """Components of a boolean mask on the torus (edge neighbours), as sets of cells."""
    n1, n2 = mask.shape
    seen, parts = set(), []
    for start in zip(*np.nonzero(mask), strict=True):
        start = (int(start[0]), int(start[1]))
        if start in seen:
            continue
        part, todo = set(), deque([start])
        seen.add(start)
        while todo:
            i, j = todo.popleft()
            part.add((i, j))
            for a, b in ((i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)):
                cell = (a % n1, b % n2)
                if mask[cell] and cell not in seen:
                    seen.add(cell)
                    todo.append(cell)
        parts.append(frozenset(part))
    return parts


# ---------------------------------------------------------------------------
# the map
# ---------------------------------------------------------------------------


@pytest.mark.slow
def test_feasible_cells_re_verify_by_an_independent_solve_and_eigenvalues(case):
    problem, nlp, scenario, dims, gmap = case
    model, law = problem.model, problem.model.contact_law
    assert gmap.feasible.sum() >= 1, "no feasible cell: the test set-up is wrong"
    boundary = scenario.shape.sample(SAMPLES)  # shape frame = body frame (circle)
    np.testing.assert_allclose(gmap.s, np.arange(SAMPLES) / SAMPLES, atol=1e-12)
    outline = scenario.shape.sample(problem.outline_samples)
    mu = float(law.force_ratio(problem.slope_max))
    weight = np.array([*(scenario.mass * scenario.gravity), 0.0])
    lo, hi = _bounds(model.topology, dims)
    cells = [tuple(int(v) for v in c) for c in np.argwhere(gmap.feasible)][:2]
    for i, j in cells:
        rows = [i, j]
        fd = distribute_forces(boundary.points[rows], boundary.normals[rows], weight, mu,
                               problem.f_min, problem.f_max)  # fmt: skip
        assert fd.feasible
        load = contact_loading(law, boundary.points[rows], boundary.normals[rows],
                               boundary.rho[rows], 0.012, fd.f_n, fd.f_t)  # fmt: skip
        geometry = ContactGeometry(boundary.points[rows], boundary.normals[rows],
                                   boundary.curvature[rows])  # fmt: skip
        comb = Combination(geometry, scenario.pose, scenario.mass, scenario.inertia,
                           outline.points, outline.normals, load.dn, load.c,
                           gravity=scenario.gravity)  # fmt: skip
        q0, d0 = _start(model, load.pad_centres + scenario.pose[:2], lo, hi)  # θ = 0
        result = nlp.solve(comb, lo, hi, dims0=d0, q_g0=q0)
        assert result.success, (i, j, result.status, result.message)
        np.testing.assert_allclose(result.dims[[2, 3]], dims[[2, 3]])  # the given gripper
        lin = model.linearize(result.point)
        sigma = -float(np.max(np.linalg.eigvals(lin.A).real))
        assert sigma > 0
        np.testing.assert_allclose(result.decay_rate, sigma, rtol=1e-6)
        assert bool(np.all(criterion(lin.D, lin.Kp, lin.Kd).certified))
        assert gmap.decay_rate[i, j] > 0 and gmap.margin[i, j] > 0


@pytest.mark.slow
def test_feasible_pairs_are_mirror_images_and_include_the_antipodal_squeeze(case):
    # parallel jaws close horizontally at one height: on a circle the contacts of
    # a feasible pair are mirror images in the vertical axis, s1 + s2 ≡ 1/2; the
    # horizontal antipodal pair (left pad at s = 1/2, right at 0) holds the apple
    # by friction: 2 μ f_n ≥ m g with f_n ≤ f_max
    problem, _, scenario, _, gmap = case
    for i, j in np.argwhere(gmap.feasible):
        assert math.isclose((gmap.s[i] + gmap.s[j]) % 1.0, 0.5, abs_tol=1e-9), (i, j)
    mu_eff = problem.friction_margin * problem.model.contact_law.mu
    assert 2 * mu_eff * problem.f_max > scenario.mass * 9.81
    assert gmap.feasible[SAMPLES // 2, 0]
    assert gmap.status[SAMPLES // 2, 0] == "Solve_Succeeded"


@pytest.mark.slow
def test_infeasible_cells_carry_a_status_and_a_reason(case):
    *_, gmap = case
    bad = ~gmap.feasible
    assert np.all(gmap.status[bad] != "") and np.all(gmap.message[bad] != "")
    assert np.all(
        np.isin(gmap.status[gmap.feasible], ("Solve_Succeeded", "Solved_To_Acceptable_Level"))
    )
    assert np.all(gmap.status[np.eye(SAMPLES, dtype=bool)] == "Same_Sample")
    assert np.all(~gmap.feasible[np.eye(SAMPLES, dtype=bool)])
    cheap = np.isin(gmap.status, ("Preselect_Rejected", "Force_Infeasible", "Unreachable"))
    assert cheap.sum() > 0
    assert np.all(np.isnan(gmap.margin[cheap]))  # rejected before any NLP solve
    solved = ~cheap & ~np.eye(SAMPLES, dtype=bool)
    assert np.sum(solved) <= gmap.n_solves <= 2 * np.sum(solved)  # attempts = 2
    assert np.all(np.isfinite(gmap.total_force[gmap.feasible]))
    assert np.all(gmap.total_force[gmap.feasible] >= gmap.force_bound[gmap.feasible] * (1 - 1e-6))


@pytest.mark.slow
def test_regions_partition_the_feasible_cells_like_a_torus_flood_fill(case):
    *_, gmap = case
    labels = gmap.regions.labels
    assert np.array_equal(labels > 0, gmap.feasible)  # every feasible cell in one region
    parts = _flood_fill(gmap.feasible)
    found = [frozenset(map(tuple, r.cells.tolist())) for r in gmap.regions.regions]
    assert sorted(map(sorted, found)) == sorted(map(sorted, parts))
    assert sum(r.size for r in gmap.regions.regions) == gmap.feasible.sum()
    for r in gmap.regions.regions:
        assert np.all(labels[tuple(r.cells.T)] == r.label)


@pytest.mark.slow
def test_arcs_cover_exactly_the_positions_with_a_feasible_partner(case):
    *_, gmap = case
    for arcs, axis in ((gmap.arcs1, 1), (gmap.arcs2, 0)):
        want = {int(i) for i in np.flatnonzero(gmap.feasible.any(axis=axis))}
        got = [i for arc in arcs for i in arc.indices]
        assert sorted(got) == sorted(want) and len(got) == len(set(got))
        for arc in arcs:  # contiguous modulo N, bounded by positions without partner
            steps = np.diff(arc.indices) % SAMPLES
            assert np.all(steps == 1)
            if not arc.full:
                assert (arc.indices[0] - 1) % SAMPLES not in want
                assert (arc.indices[-1] + 1) % SAMPLES not in want
            for i in arc.indices:
                assert arc.contains(gmap.s[i])


# ---------------------------------------------------------------------------
# HDF5 and xarray
# ---------------------------------------------------------------------------


@pytest.mark.slow
def test_write_stores_units_and_the_s1_s2_dimension_scales(case, tmp_path):
    *_, gmap = case
    path = tmp_path / "regions.h5"
    with h5py.File(path, "w") as f:
        f.attrs["status"] = "running"
    results.append_region_map(path, "apple_regions", gmap)
    results.append_region_map(path, "again", gmap)
    with h5py.File(path, "r") as f:
        assert f.attrs["status"] == "running"
        assert set(f["regions"]) == {"apple_regions", "again"}
        g = f["regions/apple_regions"]
        for name, ds in g.items():
            assert "units" in ds.attrs, name
            if ds.ndim == 2:
                assert ds.dims[0][0].name.endswith("s1"), name
                assert ds.dims[1][0].name.endswith("s2"), name
        assert g["decay_rate"].attrs["units"] == "1/s" and g["margin"].attrs["units"] == "1"
        np.testing.assert_array_equal(g["feasible"][()], gmap.feasible)
        np.testing.assert_array_equal(g["s1"][()], gmap.s)
        np.testing.assert_array_equal(g["region"][()], gmap.regions.labels)
        assert [v.decode() if isinstance(v, bytes) else v for v in g["status"][0]] == list(
            gmap.status[0]
        )
        np.testing.assert_allclose(g.attrs["arcs1_extent"], [a.extent for a in gmap.arcs1])
    with pytest.raises(ResultsError, match="already has /regions/again"):
        results.append_region_map(path, "again", gmap)
    results.append_region_map(path, "again", gmap, overwrite=True)  # replaced, not duplicated
    with h5py.File(path, "r") as f:
        assert set(f["regions"]) == {"apple_regions", "again"}


@pytest.mark.slow
def test_xarray_opens_the_map_with_coordinates_s1_and_s2(case, tmp_path):
    xr = pytest.importorskip("xarray")
    pytest.importorskip("h5netcdf")
    *_, gmap = case
    path = tmp_path / "regions.h5"
    h5py.File(path, "w").close()
    results.append_region_map(path, "apple_regions", gmap)
    with xr.open_dataset(path, group="regions/apple_regions", engine="h5netcdf",
                         phony_dims="access") as ds:  # fmt: skip
        assert "s1" in ds.coords and "s2" in ds.coords
        assert ds["feasible"].dims == ("s1", "s2")
        assert ds["s1_feasible"].dims == ("s1",)
        np.testing.assert_allclose(ds["s1"].values, gmap.s)
        np.testing.assert_array_equal(ds["feasible"].values.astype(bool), gmap.feasible)
        np.testing.assert_allclose(ds["decay_rate"].values, gmap.decay_rate, equal_nan=True)


def test_to_dataset_puts_every_array_on_the_s1_s2_axes():
    s = np.arange(4) / 4
    feasible = np.zeros((4, 4), dtype=bool)
    feasible[2, 0] = feasible[3, 3] = True
    from codesign.maps import stable_arcs, stable_regions
    from codesign.planning import RegionTimings

    nan = np.full((4, 4), np.nan)
    gmap = GraspRegionMap(
        s=s, feasible=feasible, margin=nan, decay_rate=nan, total_force=nan, force_bound=nan,
        status=np.full((4, 4), "x"), message=np.full((4, 4), "y"),
        regions=stable_regions(feasible), arcs1=stable_arcs(s, feasible.any(axis=1)),
        arcs2=stable_arcs(s, feasible.any(axis=0)), object_name="o", dims_lower=np.zeros(1),
        dims_upper=np.zeros(1), dimension_names=("d",), objective="forces", n_solves=0,
        n_reach=0, timings=RegionTimings(0, 0, 0, 0, 0, 0, 0),
    )  # fmt: skip
    bundle = gmap.to_dataset()
    axes = {n for n, c in bundle.coords.items() if c.dims == (n,)}
    assert axes == {"s1", "s2"} == set(bundle.coords)
    assert tuple(bundle.attrs["axes"]) == ("s1", "s2")
    for name, a in bundle.data_vars.items():
        assert set(a.dims) <= axes and a.ndim == len(a.dims), name
        assert isinstance(a.attrs["units"], str)
    np.testing.assert_array_equal(bundle["feasible"].values, feasible)
    assert bundle["s1_feasible"].dims == ("s1",) and bundle["decay_rate"].attrs["units"] == "1/s"
    # (2, 0) and (3, 3) are diagonal neighbours only (also across s2 = 1 ≡ 0): two
    # regions; s1 ∈ {2, 3} is one arc, s2 ∈ {3, 0} one arc through s = 1 ≡ 0; cell
    # edges half-way between the samples
    assert bundle.attrs["n_regions"] == 2
    np.testing.assert_allclose(bundle.attrs["arcs1_lower"], [0.375])
    np.testing.assert_allclose(bundle.attrs["arcs2_lower"], [0.625])
    np.testing.assert_allclose(bundle.attrs["arcs2_upper"], [0.125])


# ---------------------------------------------------------------------------
# bad input
# ---------------------------------------------------------------------------


def test_a_gripper_without_exactly_two_pads_is_refused():
    problem = _problem("whole_arm_3r")
    nlp = _nlp(problem)
    scenario = ObjectScenario.from_shape("disc", Circle(0.05), (0.0, 0.2, 0.0), mass=0.2)
    with pytest.raises(ValueError, match="k = 2"):
        grasp_region_map(nlp, scenario, problem.model.topology.dimension_nominal)


def test_too_few_samples_are_refused():
    problem = _problem()
    nlp = _nlp(problem)
    scenario = ObjectScenario.from_shape("disc", Circle(0.05), (0.0, 0.2, 0.0), mass=0.2)
    dims = problem.model.topology.dimension_nominal
    with pytest.raises(ValueError, match="samples"):
        grasp_region_map(nlp, scenario, dims, free=FREE, samples=2)
