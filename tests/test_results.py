"""Tests of codesign.results: the HDF5 results file, written, killed, resumed and read back."""

from __future__ import annotations

import datetime
import itertools
import math
import subprocess
import sys
import warnings
from dataclasses import replace
from functools import cache
from pathlib import Path

import h5py
import numpy as np
import pytest
from problems import RUBBER, random_grasp

import codesign
import gripper_topologies
from codesign import results
from codesign.contact import HertzWalton
from codesign.maps import gain_section
from codesign.model import ContactGeometry, GraspModel, GraspPoint
from codesign.nlp import CodesignResult, GraspProblem, NLPOptions, verify
from codesign.objects import Ellipse, Polygon
from codesign.results import FeasibilityRow, IncompleteResultsWarning, ResultsWriter
from codesign.scenario import CombinationSet, ForceStage
from codesign.stability import SimulationResult

TESTS = Path(__file__).resolve().parent
STUDY_TOML = (
    '# a study — with ünïcode, comments and trailing spaces   \nname = "unit"\n\n'
    '[object]\nshape = "ellipse"   # semi-axes [m]\na = 0.12\nb = 0.08\n\n\n'
)
FIXTURE = GraspModel(gripper_topologies.load("fixture", k=2, pad_radius=0.01), RUBBER)
M_COMBOS = {"ellipse": 7, "plate": 5}  # combinations per object
CELLS = (2, 1, 1, 3)  # cells per fixture dimension (pad1_x, pad1_y, pad2_x, pad2_y)
CHUNK = 3  # combinations per work chunk
_J = np.array([[0.0, -1.0], [1.0, 0.0]])


# ---------------------------------------------------------------------------
# a small synthetic run
# ---------------------------------------------------------------------------


def _objects():
    ellipse = Ellipse(a=0.12, b=0.08).sample(12)
    plate = Polygon.rectangle(0.1, 0.06).sample(10)  # flat edges (rho = inf) and corners
    return {
        "ellipse": (ellipse, {"mass": 0.6, "inertia": 2.5e-3, "pose": (0.02, 0.17, 0.1)}),
        "plate": (plate, {"mass": 0.3, "inertia": 1.1e-3, "pose": (0.0, 0.1, 0.0),
                          "gravity": (0.0, -9.81), "wrench": (0.5, 0.0, 0.01)}),
    }  # fmt: skip


def _combination_tables(name: str):
    m, k = M_COMBOS[name], 2
    rng = np.random.default_rng(len(name))
    pairs = list(itertools.permutations(range(10), 2))[:m]
    kept = np.arange(m) % 4 != 3
    reasons = tuple("feasible" if ok else "friction cones cannot balance" for ok in kept)
    feasible = kept & (np.arange(m) % 3 != 1)
    nan_rows = lambda a: np.where(feasible.reshape((m,) + (1,) * (a.ndim - 1)), a, np.nan)  # noqa: E731
    combos = CombinationSet(np.array(pairs), kept, reasons)
    stage = ForceStage(
        feasible=feasible,
        status=np.where(feasible, "optimal", np.where(kept, "infeasible", "Preselect_Rejected")),
        reason=np.where(feasible, "feasible", "exceeds f_max"),
        f_n=nan_rows(rng.uniform(1, 5, (m, k))), f_t=nan_rows(rng.uniform(-1, 1, (m, k))),
        forces=nan_rows(rng.normal(size=(m, k, 2))), objective=nan_rows(rng.uniform(1, 9, m)),
        dn=nan_rows(rng.uniform(1e-4, 1e-3, (m, k))),
        slopes=nan_rows(rng.uniform(-0.3, 0.3, (m, k))),
        pad_centres=nan_rows(rng.normal(size=(m, k, 2))),
        approach=nan_rows(rng.normal(size=(m, k, 2))),
        mu_eff=0.7,
    )  # fmt: skip
    return combos, stage


def _cells():
    lo, hi = FIXTURE.topology.dimension_lower, FIXTURE.topology.dimension_upper
    edges = [np.linspace(a, b, c + 1) for a, b, c in zip(lo, hi, CELLS, strict=True)]
    index = list(itertools.product(*(range(c) for c in CELLS)))  # C order, last fastest
    lower = np.array([[e[i] for e, i in zip(edges, idx, strict=True)] for idx in index])
    upper = np.array([[e[i + 1] for e, i in zip(edges, idx, strict=True)] for idx in index])
    return lower, upper, edges


def _rows(name: str, combination: int) -> list[FeasibilityRow]:
    """Hand-made outcomes of every cell of one combination (deterministic)."""
    n_cells = math.prod(CELLS)
    rng = np.random.default_rng([M_COMBOS[name], combination])
    out = []
    for cell in range(n_cells):
        ok = bool(rng.random() < 0.5)
        out.append(FeasibilityRow(
            scenario=name if cell % 2 else list(M_COMBOS).index(name),  # both spellings
            combination=combination, cell=cell, success=ok,
            status="Solve_Succeeded" if ok else "Infeasible_Problem_Detected",
            message="" if ok else "IPOPT: Infeasible_Problem_Detected",
            iterations=int(rng.integers(1, 90)), attempts=1 + cell % 3,
            solve_time=float(rng.uniform(0.01, 0.2)), objective=float(rng.uniform(1, 5)),
            margin=float(rng.uniform(-1, 1)), decay_rate=float(rng.uniform(-1, 5)),
            certified=ok and cell % 3 == 0, reach_residual=float(rng.uniform(0, 1e-6)),
            dims=rng.uniform(-0.2, 0.2, 4), q_g=np.zeros(0), gains=np.zeros(0),
            dn=rng.uniform(1e-4, 1e-3, 2), slopes=rng.uniform(-0.3, 0.3, 2),
            f_n=rng.uniform(1, 5, 2), f_t=None if ok else rng.uniform(-1, 1, 2),
            tau_star=np.zeros(0),
        ))  # fmt: skip
    return out


def _chunks() -> list[list[FeasibilityRow]]:
    out = []
    for name, m in M_COMBOS.items():
        for start in range(0, m, CHUNK):
            out.append([r for j in range(start, min(start + CHUNK, m)) for r in _rows(name, j)])
    return out


def _declare(writer: ResultsWriter) -> None:
    for name, (boundary, kwargs) in _objects().items():
        writer.write_object(name, boundary, **kwargs)
        writer.write_combinations(name, *_combination_tables(name))
    lower, upper, _ = _cells()
    writer.start_feasibility(FIXTURE, lower, upper, CELLS)


def _rectangle_fixture(law, w=0.04, r=0.01, delta=(6e-4, 9e-4)):
    """Two pads on the flat faces x = ±w of a rectangle (as in tests/test_model.py)."""
    model = GraspModel(gripper_topologies.load("fixture", k=2, pad_radius=r), law)
    geometry = ContactGeometry(
        points=[[-w, 0.0], [w, 0.0]], normals=[[-1.0, 0.0], [1.0, 0.0]], curvature=[0.0, 0.0]
    )
    point = GraspPoint(
        q=np.zeros(3), dims=np.array([-(w + r - delta[0]), 0.0, w + r - delta[1], 0.0]),
        gains=np.zeros(0), geometry=geometry, slopes=np.zeros(2), mass=0.5, inertia=1e-3,
    )  # fmt: skip
    return model, replace(point, wrench=-model.equilibrium(point).object_residual)


def _result(model: GraspModel, point: GraspPoint) -> CodesignResult:
    """A CodesignResult of a grasp point, its solution record from ``nlp.verify``."""
    n = model.controller.n_gains
    problem = GraspProblem(model, f_min=1e-9, f_max=1e9, gain_lower=np.full(n, -1e9),
                           gain_upper=np.full(n, 1e9))  # fmt: skip
    record = verify(problem, NLPOptions(stability="none"), point)
    return CodesignResult(
        success=True, status="Solve_Succeeded", message="", iterations=17, solve_time=0.25,
        objective=float(np.sum(record.forces**2)), verification=record,
    )  # fmt: skip


@cache
def _designs():
    """id -> (model, CodesignResult, SimulationResult or None)."""
    law = HertzWalton(G=0.5e6, nu=0.47, mu=0.8, b_n=1.0, b_t=0.01)
    rect_model, rect_point = _rectangle_fixture(law)
    curved = random_grasp(FIXTURE, np.random.default_rng(2), gravity=(0.0, 0.0))
    arm = GraspModel(gripper_topologies.load("whole_arm_2r"), RUBBER)
    arm_point = random_grasp(arm, np.random.default_rng(5))
    t = np.linspace(0.0, 0.1, 11)
    sim = SimulationResult(
        t=t, q=np.outer(np.exp(-3 * t), [1e-4, 0, 0]),
        qd=np.outer(-3 * np.exp(-3 * t), [1e-4, 0, 0]),
        dn=np.tile([6e-4, 9e-4], (11, 1)), slipping=np.zeros((11, 2), bool),
        verdict="inconclusive", rate=3.1, predicted_rate=3.0,
        perturbation=np.array([1e-4, 0, 0]), success=True,
        message="The solver successfully reached the end of the integration interval.",
        wall_time=0.5, horizon_needed=1.0, reason="0.1 s simulated of the 1 s needed",
    )  # fmt: skip
    return {
        "rectangle": (rect_model, _result(rect_model, rect_point), sim),
        "curved": (FIXTURE, _result(FIXTURE, curved), None),
        "arm": (arm, _result(arm, arm_point), None),
    }


@cache
def _gain_map():
    model, result, _ = _designs()["arm"]
    return gain_section(model, result.point, ("kpas", "kdas"), resolution=(6, 5),
                        robust_resolution=21)  # fmt: skip


def _finish(writer: ResultsWriter, timings: float = 1.0) -> None:
    for key, (model, result, sim) in _designs().items():
        writer.write_design(key, result, model, sim, scenario="ellipse", combination=2, cell=1)
    writer.write_map("arm_kpas_kdas", _gain_map(), design="arm")
    writer.write_timings({"force_stage": 0.5 * timings}, total=timings)
    writer.complete()


def _commit_mode(mode: str) -> None:
    """Set the writer's commits for a crash child: ``"eager"`` commits at every change,
    ``"rare"`` only at the end (``tests/test_crash.py``)."""
    from codesign.results import _writer

    if mode == "eager":
        _writer.COMMIT_INTERVAL, _writer.COMMIT_SHARE = 0.0, float("inf")
    else:
        _writer.COMMIT_INTERVAL = 1e9


def _uninterrupted(path: Path) -> Path:
    with ResultsWriter(path, STUDY_TOML, "unit") as writer:
        _declare(writer)
        for chunk in _chunks():
            writer.append_feasibility(chunk)
        _finish(writer)
    return path


def _start_and_stop(path: Path, n_chunks: int) -> None:
    """Write the declarations and ``n_chunks`` chunks (last ones first); no complete()."""
    writer = ResultsWriter(path, STUDY_TOML, "unit")
    _declare(writer)
    for chunk in _chunks()[::-1][:n_chunks]:
        writer.append_feasibility(chunk)
    writer.close()


def _resume_and_finish(path: Path) -> None:
    with ResultsWriter.resume(path) as writer:
        _declare(writer)  # checked against the stored declarations, not rewritten
        todo = {name: set(writer.pending(name).tolist()) for name in M_COMBOS}
        for chunk in _chunks():
            rows = [r for r in chunk if r.combination in todo[_name(r.scenario)]]
            if rows:
                writer.append_feasibility(rows)
        _finish(writer, timings=7.0)


def _name(scenario) -> str:
    return scenario if isinstance(scenario, str) else list(M_COMBOS)[scenario]


def _snapshot(path: Path) -> dict:
    """Every group/dataset with dtype, shape, values, attributes and attached scales.

    Skips /timings and the timestamps (root ``created``, ``resumed_at``, ``finished``).
    """
    out = {}
    with h5py.File(path, "r") as f:
        out["/"] = {
            k: f.attrs[k] for k in f.attrs if k not in ("created", "resumed_at", "finished")
        }

        def visit(name, obj):
            if name.split("/")[0] == "timings" and "/" in name:
                return
            attrs = {
                k: obj.attrs[k] for k in obj.attrs if k not in ("DIMENSION_LIST", "REFERENCE_LIST")
            }
            if isinstance(obj, h5py.Dataset):
                scales = [[s.name for s in obj.dims[i].values()] for i in range(obj.ndim)]
                value = obj.asstr()[()] if h5py.check_string_dtype(obj.dtype) else obj[()]
                out[name] = (str(obj.dtype), obj.shape, np.asarray(value), attrs, scales)
            else:
                out[name] = attrs

        f.visititems(visit)
    return out


def _assert_same_files(a: Path | dict, b: Path) -> None:
    """File ``b`` equals file ``a`` (or ``a``'s :func:`_snapshot`, taken once for many ``b``)."""
    sa, sb = (a if isinstance(a, dict) else _snapshot(a)), _snapshot(b)
    assert sorted(sa) == sorted(sb)
    for key in sa:
        x, y = sa[key], sb[key]
        if isinstance(x, dict):
            assert x.keys() == y.keys(), key
            for k in x:
                np.testing.assert_array_equal(x[k], y[k], err_msg=f"{key} attr {k}")
            continue
        assert x[0] == y[0] and x[1] == y[1] and x[4] == y[4], key
        np.testing.assert_array_equal(x[2], y[2], err_msg=key)  # NaN == NaN here
        assert x[3].keys() == y[3].keys(), key
        for k in x[3]:
            np.testing.assert_array_equal(x[3][k], y[3][k], err_msg=f"{key} attr {k}")


@pytest.fixture(scope="module")
def run_file(tmp_path_factory) -> Path:
    """One uninterrupted run, shared by the tests that only read it."""
    return _uninterrupted(tmp_path_factory.mktemp("results") / "run.h5")


# ---------------------------------------------------------------------------
# writing and reading back
# ---------------------------------------------------------------------------


def test_a_written_run_reads_back_the_values_that_were_written(run_file):
    path = run_file
    lower, upper, edges = _cells()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a complete file opens without a warning
        res = results.open(path)
    with res:
        assert res.complete and res.status == "complete"
        assert list(res.objects) == ["ellipse", "plate"]
        for name, (boundary, kwargs) in _objects().items():
            obj = res.objects[name]
            for field in ("s", "points", "normals", "curvature", "rho", "centres"):
                np.testing.assert_array_equal(getattr(obj, field), getattr(boundary, field))
            assert obj.kind.tolist() == boundary.kind.tolist()
            assert obj.mass == kwargs["mass"] and obj.inertia == kwargs["inertia"]
            np.testing.assert_array_equal(obj.pose, kwargs["pose"])
            combos, stage = _combination_tables(name)
            view = res.combinations[name]
            np.testing.assert_array_equal(view.indices, combos.indices)
            np.testing.assert_array_equal(view.preselected, combos.kept)
            assert view.preselect_reason.tolist() == list(combos.reasons)
            assert view.force_status.tolist() == stage.status.tolist()
            for mine, theirs in (("f_n", "f_n"), ("forces", "forces"), ("dn", "dn"),
                                 ("c", "slopes"), ("pad_centres", "pad_centres"),
                                 ("approach", "approach")):  # fmt: skip
                np.testing.assert_array_equal(getattr(view, mine), getattr(stage, theirs))
            assert view.mu_eff == 0.7
        feas = res.feasibility
        np.testing.assert_array_equal(feas.cell_lower, lower)
        np.testing.assert_array_equal(feas.cell_upper, upper)
        for d, name in enumerate(FIXTURE.topology.dimension_names):
            np.testing.assert_allclose(feas.edges[name], edges[d], rtol=0, atol=1e-15)
        for name, m in M_COMBOS.items():
            table = feas[name]
            assert table.complete and table.done.shape == (m, math.prod(CELLS))
            for j in range(m):
                for row in _rows(name, j):
                    c = row.cell
                    assert table.feasible[j, c] == row.success
                    assert table.status[j, c] == row.status
                    assert table.message[j, c] == row.message
                    assert table.iterations[j, c] == row.iterations
                    assert table.margin[j, c] == row.margin
                    assert table.decay_rate[j, c] == row.decay_rate
                    np.testing.assert_array_equal(table.dims[j, c], row.dims)
                    expected_ft = np.full(2, np.nan) if row.f_t is None else row.f_t
                    np.testing.assert_array_equal(table.f_t[j, c], expected_ft)
        for key, (model, result, sim) in _designs().items():
            design = res.designs[key]
            lin = model.linearize(result.point)
            np.testing.assert_array_equal(design.dims, result.dims)
            np.testing.assert_array_equal(design.q, result.point.q)
            np.testing.assert_array_equal(design.gains, result.gains)
            assert design.gain_names == model.controller.gain_names
            assert design.dimension_names == model.topology.dimension_names
            np.testing.assert_allclose(design.Kp, lin.Kp, rtol=1e-12)
            np.testing.assert_allclose(design.Kd, lin.Kd, rtol=1e-12)
            np.testing.assert_allclose(design.D, lin.D, rtol=1e-12)
            eig = np.sort_complex(np.linalg.eigvals(lin.A))
            np.testing.assert_allclose(np.sort_complex(design.eigenvalues), eig, rtol=1e-9)
            assert design.margin == result.margin and design.certified == result.certified
            assert design.scenario == "ellipse" and design.combination == 2 and design.cell == 1
            np.testing.assert_allclose(design.contacts.f_n, result.f_n, rtol=1e-12)
            np.testing.assert_allclose(design.contacts.force, result.forces, rtol=1e-12)
            assert design.contacts.law["G"] == model.contact_law.G
            if sim is None:
                assert design.simulation is None
            else:
                assert design.simulation.verdict == "inconclusive"
                assert design.simulation.rate == 3.1 and design.simulation.predicted_rate == 3.0
                assert design.simulation.horizon_needed == 1.0
                assert design.simulation.reason == "0.1 s simulated of the 1 s needed"
                np.testing.assert_array_equal(design.simulation.q, sim.q)
        gmap = _gain_map()
        view = res.maps["arm_kpas_kdas"]
        assert view.axes == ("kpas", "kdas") and view.design == "arm"
        np.testing.assert_array_equal(view.values["kpas"], gmap.values[0])
        np.testing.assert_array_equal(view.margin, gmap.margin)
        np.testing.assert_array_equal(view.certified, gmap.certified)
        np.testing.assert_array_equal(view.decay_rate, gmap.decay_rate)
        assert view.units["kpas"] == "N*m/rad" and view.units["margin"] == "1"
        assert dict(res.timings) == {"force_stage": 0.5, "total": 1.0}


def test_a_simulation_stored_without_its_horizon_reads_as_unknown(run_file, tmp_path):
    import shutil

    path = tmp_path / "before_the_horizon.h5"
    shutil.copy(run_file, path)
    with h5py.File(path, "r+") as f:  # as written before horizon_needed and reason were stored
        del f["designs/rectangle/simulation/horizon_needed"]
        del f["designs/rectangle/simulation/reason"]
    with results.open(path, warn=False) as res:
        sim = res.designs["rectangle"].simulation
        assert math.isnan(sim.horizon_needed) and sim.reason == ""
        assert sim.verdict == "inconclusive"


def test_every_dataset_carries_a_units_attribute(run_file):
    path = run_file
    seen = []

    def visit(name, obj):
        if isinstance(obj, h5py.Dataset):
            # one unit string, or (layout 1.3) per-entry units instead of it
            assert ("units" in obj.attrs) != ("entry_units" in obj.attrs), name
            is_text = h5py.check_string_dtype(obj.dtype) is not None
            if "entry_units" in obj.attrs:  # one unit per entry of the trailing axes
                unit = obj.attrs["entry_units"]
                assert isinstance(unit, np.ndarray), name
                assert not is_text and unit.ndim >= 1 and all(unit.flat), name
                assert obj.shape[obj.ndim - unit.ndim :] == unit.shape, name
                assert len(set(unit.flat)) > 1, name  # a shared unit is one string
            else:
                unit = obj.attrs["units"]
                assert isinstance(unit, str), name  # every units attribute is one string
                assert (unit == "") == is_text, name  # "" marks labels and strings, only them
            seen.append((name, unit))

    with h5py.File(path, "r") as f:
        f.visititems(visit)
        assert f["maps/arm_kpas_kdas/margin"].attrs["units"] == "1"  # dimensionless is "1"
        assert f["designs/arm/decay_rate"].attrs["units"] == "1/s"
        q_units = f["designs/arm/q"].attrs["entry_units"]  # one per entry
        assert q_units.tolist() == ["m", "m", "rad", "rad", "rad"]
        assert f["feasibility/ellipse/solve_time"].attrs["units"] == "s"
        assert f["timings/total"].attrs["units"] == "s"
    assert len(seen) > 150


def test_root_attributes_hold_version_git_hash_time_status_and_the_verbatim_toml(run_file):
    path = run_file
    with h5py.File(path, "r") as f:
        attrs = dict(f.attrs)
    assert attrs["study_toml"] == STUDY_TOML  # byte for byte, comments and spaces included
    assert attrs["study_name"] == "unit"
    assert attrs["codesign_version"] == codesign.__version__
    assert attrs["status"] == "complete"
    assert attrs["format_version"] == results.FORMAT_VERSION
    created = datetime.datetime.fromisoformat(attrs["created"])
    assert created.utcoffset() == datetime.timedelta(0)
    assert abs((datetime.datetime.now(datetime.UTC) - created).total_seconds()) < 600
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=TESTS, capture_output=True, text=True)
    expected = head.stdout.strip() if head.returncode == 0 else "unknown"
    assert attrs["git_hash"].split("+")[0] == expected
    with results.open(path) as res:
        assert res.study_toml == STUDY_TOML and res.version == codesign.__version__


# ---------------------------------------------------------------------------
# interruption, failure and resume
# ---------------------------------------------------------------------------


def test_a_writer_stopped_midway_reads_back_as_not_complete(tmp_path):
    path = tmp_path / "stopped.h5"
    _start_and_stop(path, n_chunks=2)
    with pytest.warns(IncompleteResultsWarning, match="running"):
        res = results.open(path)
    with res:
        assert not res.complete and res.status == "running"
        done = {name: res.feasibility[name].done for name in M_COMBOS}
    # the two chunks written were the last ones: plate's combinations 3, 4 and 0, 1, 2
    assert done["plate"].all() and not done["ellipse"].any()
    with ResultsWriter.resume(path) as writer:
        np.testing.assert_array_equal(writer.pending("ellipse"), np.arange(M_COMBOS["ellipse"]))
        assert writer.pending("plate").size == 0


@pytest.mark.slow
def test_killed_process_leaves_a_running_file_that_resumes_to_the_uninterrupted_file(
    tmp_path, run_file
):
    reference = run_file
    path = tmp_path / "killed.h5"
    child = (
        "import os, signal, sys\n"
        f"sys.path.insert(0, {str(TESTS)!r})\n"
        "from pathlib import Path\n"
        "import test_results as T\n"
        "from codesign.results import ResultsWriter\n"
        f"w = ResultsWriter(Path({str(path)!r}), T.STUDY_TOML, 'unit')\n"
        "T._declare(w)\n"
        "for chunk in T._chunks()[::-1][:3]:\n"
        "    w.append_feasibility(chunk)\n"
        "os.kill(os.getpid(), signal.SIGKILL)\n"  # no close, no complete
    )
    proc = subprocess.run([sys.executable, "-c", child], cwd=TESTS, capture_output=True, text=True)
    assert proc.returncode == -9, proc.stderr
    with pytest.warns(IncompleteResultsWarning):
        with results.open(path) as res:
            assert res.status == "running" and not res.complete
            n_done = sum(int(res.feasibility[n].done.sum()) for n in M_COMBOS)
    assert 0 < n_done < sum(M_COMBOS.values()) * math.prod(CELLS)
    _resume_and_finish(path)
    _assert_same_files(reference, path)
    with results.open(path) as res:
        assert res.complete and res.timings["total"] == 7.0  # timings are this run's


@pytest.mark.slow
@pytest.mark.parametrize("stage", ["feasibility", "designs"])
def test_closed_then_resumed_file_equals_the_uninterrupted_file(tmp_path, run_file, stage):
    path = tmp_path / "closed.h5"
    if stage == "feasibility":
        _start_and_stop(path, n_chunks=1)
    else:  # stopped after all units and while writing the designs: they are replaced
        writer = ResultsWriter(path, STUDY_TOML, "unit")
        _declare(writer)
        for chunk in _chunks():
            writer.append_feasibility(chunk)
        model, result, _ = _designs()["curved"]
        writer.write_design("arm", result, model)  # a stale design under the same id
        writer.write_map("arm_kpas_kdas", _gain_map())
        writer.close()
    _resume_and_finish(path)
    _assert_same_files(run_file, path)


@pytest.mark.slow
def test_file_comparison_sees_one_changed_unit(tmp_path, run_file):
    """The equality check above is not vacuous: one margin off by 1e-12 is a difference."""
    path = tmp_path / "short.h5"
    with ResultsWriter(path, STUDY_TOML, "unit") as writer:
        _declare(writer)
        for chunk in _chunks():
            writer.append_feasibility([replace(chunk[0], margin=chunk[0].margin + 1e-12)])
            writer.append_feasibility(chunk[1:])
        _finish(writer)
    with pytest.raises(AssertionError):
        _assert_same_files(run_file, path)


def test_an_exception_inside_the_writer_marks_the_file_failed_and_propagates(tmp_path):
    path = tmp_path / "failed.h5"
    with pytest.raises(RuntimeError, match="solver exploded"):
        with ResultsWriter(path, STUDY_TOML, "unit") as writer:
            _declare(writer)
            writer.append_feasibility(_chunks()[0])
            raise RuntimeError("solver exploded")
    with pytest.warns(IncompleteResultsWarning, match="failed"):
        with results.open(path) as res:
            assert res.status == "failed: RuntimeError: solver exploded"
            assert not res.complete


def test_resume_refuses_a_complete_file_and_a_changed_study(tmp_path, run_file):
    with pytest.raises(ValueError, match="already complete"):
        ResultsWriter.resume(run_file)
    stopped = tmp_path / "stopped.h5"
    _start_and_stop(stopped, n_chunks=1)
    boundary, kwargs = _objects()["ellipse"]
    with ResultsWriter.resume(stopped) as writer:
        with pytest.raises(ValueError, match="differs"):
            writer.write_object("ellipse", boundary, **{**kwargs, "mass": 0.7})
        lower, upper, _ = _cells()
        with pytest.raises(ValueError, match="other cells"):
            writer.start_feasibility(FIXTURE, lower * 0.5, upper * 0.5, CELLS)


def test_writer_rejects_bad_input_with_clear_errors(tmp_path, run_file):
    with pytest.raises(FileExistsError, match="resume"):
        ResultsWriter(run_file, STUDY_TOML, "unit")
    with ResultsWriter(tmp_path / "new.h5", STUDY_TOML, "unit") as writer:
        boundary, kwargs = _objects()["ellipse"]
        with pytest.raises(ValueError, match="reserved"):
            writer.write_object("cells", boundary, **kwargs)
        with pytest.raises(ValueError, match="mass must be finite and > 0"):
            writer.write_object("ellipse", boundary, **{**kwargs, "mass": -1.0})
        _declare(writer)
        with pytest.raises(ValueError, match="unknown scenario 'apple'"):
            writer.append_feasibility([FeasibilityRow("apple", 0, 0, True, "Solve_Succeeded")])
        with pytest.raises(ValueError, match="outside its"):
            writer.append_feasibility([FeasibilityRow(0, 99, 0, True, "Solve_Succeeded")])
        with pytest.raises(ValueError, match=r"dn of unit \(0, 0\) of 'ellipse' must have"):
            writer.append_feasibility([FeasibilityRow(0, 0, 0, True, "Solve_Succeeded",
                                                      dn=np.zeros(7))])  # fmt: skip
        writer.append_feasibility(_chunks()[0])
        with pytest.raises(ValueError, match="work units of 'ellipse' are not stored"):
            writer.complete()
        lower, upper, _ = _cells()
        with pytest.raises(ValueError, match="Cartesian product"):
            writer.start_feasibility(FIXTURE, lower[::-1], upper[::-1], CELLS)
        writer.complete(require_all_units=False)  # e.g. a first-feasible search
        with pytest.raises(ValueError, match="complete"):
            writer.write_timings(total=1.0)


# ---------------------------------------------------------------------------
# the file alone is enough: stiffness rebuild and xarray
# ---------------------------------------------------------------------------


def _object_stiffness_from_file(path: Path, design: str) -> np.ndarray:
    """The object block of Kp from the stored contact data, with plain numpy and h5py.

    Closed form (theory pages model, contact, dynamics,
    pads fixed while the object moves by u = (dd, dθ)): per contact, from the object-frame point p
    and outward normal ν at pose (d, θ): x = d + R p, n = −R ν (into the object), t = Ĵ n, w = x −
    d, G = [I | Ĵ w] (motion of the object-fixed point at x). Then dδn = −nᵀG u, dδt = −tᵀG u,
    the normal turns as dn = t N u with N = [κ tᵀ, κ tᵀĴw + 1] / (1 + κ(r − δn)),
    the force point moves as dx = (I − s t tᵀ) G u + (r − δn) s t dθ with
    s = 1/(1 + κ(r − δn)), and with K = ∂(f_t, f_n)/∂(δt, δn) (Prop. III.1),
    F = f_n n + f_t t: dF = n df_n + t df_t + (f_n t − f_t n) N u and
    d(w × F) = (dx − dd) × F + w × dF. Kp_obj = −Σ [dF; d(w × F)].
    """
    with h5py.File(path, "r") as f:
        g = f[f"designs/{design}"]
        c = g["contacts"]
        q = g["q"][()]
        G_mod, nu_p = float(c.attrs["law_G"]), float(c.attrs["law_nu"])
        assert c.attrs["law"] == "HertzWalton" and c.attrs["law_pairing"] == "elastic-rigid"
        data = {k: c[k][()] for k in ("point", "normal", "radius_of_curvature", "pad_radius",
                                      "dn", "dt", "c", "f_n", "f_t")}  # fmt: skip
    d, theta = q[:2], q[2]
    R = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
    cross = lambda a, b: a[0] * b[1] - a[1] * b[0]  # noqa: E731  (columnwise planar cross)
    Kp = np.zeros((3, 3))
    for i in range(data["dn"].size):
        x = d + R @ data["point"][i]
        n = -R @ data["normal"][i]
        t = _J @ n
        w = x - d
        kappa = 1.0 / data["radius_of_curvature"][i]  # 0 on a flat edge (rho = inf)
        r, dn, slope = data["pad_radius"][i], data["dn"][i], data["c"][i]
        f_n, f_t = data["f_n"][i], data["f_t"][i]
        np.testing.assert_allclose(data["dt"][i], slope * dn, rtol=1e-9)  # linear loading
        r_eff = r / (1.0 + r * kappa)
        K = (
            4
            * G_mod
            * np.sqrt(r_eff * dn)
            * np.array(
                [[4 / (3 * (2 - nu_p)), 2 * slope / (3 * (2 - nu_p))], [0.0, 1 / (1 - nu_p)]]
            )
        )
        G = np.column_stack([np.eye(2), _J @ w])  # 2×3
        d_dn, d_dt = -n @ G, -t @ G
        s = 1.0 / (1.0 + kappa * (r - dn))
        N = s * np.array([kappa * t[0], kappa * t[1], kappa * t @ (_J @ w) + 1.0])
        dx = (np.eye(2) - s * np.outer(t, t)) @ G + np.outer(t, [0.0, 0.0, (r - dn) * s])
        df_t = K[0, 0] * d_dt + K[0, 1] * d_dn
        df_n = K[1, 0] * d_dt + K[1, 1] * d_dn
        F = f_n * n + f_t * t
        dF = np.outer(n, df_n) + np.outer(t, df_t) + np.outer(f_n * t - f_t * n, N)
        dM = cross(dx - np.eye(2, 3), F[:, None]) + cross(w[:, None], dF)
        Kp -= np.vstack([dF, dM])
    return Kp


@pytest.mark.parametrize(
    "design",
    ["rectangle", "curved", "arm"],  # flat faces c = 0; flat + curved with c ≠ 0; whole arm
)
def test_object_stiffness_rebuilt_from_the_file_alone_matches_the_model(run_file, design):
    path = run_file
    model, result, _ = _designs()[design]
    Kp_model = model.linearize(result.point).Kp[:3, :3]  # all contact: pads fixed, loads constant
    Kp_file = _object_stiffness_from_file(path, design)
    assert np.max(np.abs(Kp_model - Kp_model.T)) > 0 or design == "rectangle"
    np.testing.assert_allclose(Kp_file, Kp_model, rtol=0, atol=1e-9 * np.max(np.abs(Kp_model)))
    with h5py.File(path, "r") as f:  # the stored Kp is the model's, too
        np.testing.assert_allclose(f[f"designs/{design}/Kp"][:3, :3], Kp_model, rtol=1e-12)


def test_map_opens_in_xarray_with_the_gains_as_named_axes(run_file):
    path = run_file
    gmap = _gain_map()
    with results.open(path) as res:
        ds = res.maps["arm_kpas_kdas"].to_xarray()
    assert ds["margin"].dims == ("kpas", "kdas")
    assert set(ds.coords) == {"kpas", "kdas"}
    np.testing.assert_array_equal(ds["kpas"].values, gmap.values[0])
    np.testing.assert_array_equal(ds["kdas"].values, gmap.values[1])
    np.testing.assert_array_equal(ds["decay_rate"].values, gmap.decay_rate)
    assert ds["certified"].dtype == bool
    assert ds["kpas"].attrs["units"] == "N*m/rad" and ds["decay_rate"].attrs["units"] == "1/s"
    # a point picked by gain value is the grid value there
    j, k = 4, 2
    picked = ds["margin"].sel(kpas=gmap.values[0][j], kdas=gmap.values[1][k]).item()
    assert picked == gmap.margin[j, k]
    same = results.map_dataset(path, "arm_kpas_kdas")
    np.testing.assert_array_equal(same["alpha"].values, gmap.alpha)
