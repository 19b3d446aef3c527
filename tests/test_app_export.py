"""``codesign export --linear``: a design's linear model for python-control and MATLAB.

Checked against what the export does not compute itself: the eigenvalues and decay
rate stored by the run, the second-order system ``det(λ²M + λKd + Kp) = 0``, the
model's own linearisation with the gains at zero (the open loop), python-control's
feedback interconnection, and pint's dimensional analysis of every unit.
"""

from __future__ import annotations

import dataclasses
import functools
from pathlib import Path

import numpy as np
import pytest
import scipy.io

from codesign import results
from codesign.app import stored
from codesign.app.export import LinearSystem, export_linear, linear_system
from codesign.cli import EXIT_BAD_INPUT, EXIT_OK, main

ROOT = Path(__file__).resolve().parents[1]
PLAN = ROOT / "studies" / "plan_parallel_jaw.toml"
TINY = Path(__file__).parent / "data" / "tiny_fixture.toml"

pytestmark = pytest.mark.slow  # each module runs or plans a small study (seconds)


@functools.cache
def _units():
    """pint's unit registry (imported here, not at collection: a second of every worker's)."""
    import pint

    return pint.UnitRegistry()


@pytest.fixture(scope="module")
def plan_file(tmp_path_factory):
    """A planned grasp of the parallel-jaw gripper (two prismatic joints), seconds to make."""
    out = tmp_path_factory.mktemp("export") / "plan.h5"
    argv = ["plan", str(PLAN), "--set", "search.samples=12", "--set", "maps.resolution=5",
            "--output", str(out), "-q"]  # fmt: skip
    assert main(argv) == EXIT_OK
    with results.open(out) as res:
        design = next(iter(res.designs))
    return out, design


@pytest.fixture(scope="module")
def fixture_file(tmp_path_factory):
    """A design of two stationary pads: no joints, so no inputs."""
    out = tmp_path_factory.mktemp("export") / "tiny.h5"
    assert main(["run", str(TINY), "--workers", "1", "--output", str(out), "-q"]) == EXIT_OK
    return out, "design0"


def _sorted(values) -> np.ndarray:
    values = np.asarray(values, dtype=complex)
    return values[np.lexsort((values.imag, values.real))]


@pytest.mark.parametrize("which", ["plan_file", "fixture_file"])
def test_the_exported_A_has_the_stored_eigenvalues_and_decay_rate(which, request):
    path, design = request.getfixturevalue(which)
    system = linear_system(path, design)
    with results.open(path) as res:
        d = res.designs[design]
        stored_rate, stored_eigs = float(d.decay_rate), np.asarray(d.eigenvalues)
    eigs = np.linalg.eigvals(system.A)
    assert -eigs.real.max() == pytest.approx(stored_rate, rel=1e-9)
    scale = np.abs(stored_eigs).max()
    np.testing.assert_allclose(_sorted(eigs), _sorted(stored_eigs), atol=1e-9 * scale)
    assert system.decay_rate == stored_rate


def test_the_first_order_eigenvalues_solve_the_exported_second_order_system(plan_file):
    system = linear_system(*plan_file)
    M, Kd, Kp = system.M, system.Kd, system.Kp
    for lam in np.linalg.eigvals(system.A):
        Q = lam**2 * M + lam * Kd + Kp
        # the smallest singular value of the quadratic pencil vanishes at an eigenvalue
        s = np.linalg.svd(Q, compute_uv=False)
        assert s[-1] <= 1e-9 * s[0], (lam, s[-1] / s[0])


def test_the_open_loop_is_the_models_linearisation_with_the_gains_at_zero(plan_file):
    path, design = plan_file
    system = linear_system(path, design)
    model, point, _ = stored.design_point(path, design)
    assert np.any(point.gains != 0)
    lin = model.linearize(dataclasses.replace(point, gains=np.zeros_like(point.gains)))
    np.testing.assert_allclose(system.A_open, lin.A, rtol=0, atol=1e-9 * np.abs(lin.A).max())
    np.testing.assert_allclose(system.A, system.A_open - system.B @ system.K, rtol=1e-12,
                               atol=1e-9 * np.abs(system.A).max())  # fmt: skip
    ng = len(system.input_names)
    np.testing.assert_allclose(system.Kp[3:, 3:] - system.Kp_controller, lin.Kp[3:, 3:],
                               atol=1e-9 * np.abs(system.Kp).max())  # fmt: skip
    assert system.B.shape == (2 * (3 + ng), ng) and system.K.shape == (ng, 2 * (3 + ng))


def test_python_control_closes_the_exported_loop_to_the_stored_poles(plan_file, tmp_path):
    import control  # python-control (two seconds to import: not at collection)

    path, design = plan_file
    out = export_linear(path, design, tmp_path / "design.npz")
    z = np.load(out)  # no pickle needed: names and units are string arrays
    n = z["A"].shape[0]
    plant = control.ss(z["A_open"], z["B"], np.eye(n), np.zeros((n, z["B"].shape[1])),
                       inputs=list(z["input_names"]), outputs=list(z["state_names"]))  # fmt: skip
    closed = control.feedback(plant, z["K"])  # u = -K x
    with results.open(path) as res:
        stored_eigs = np.asarray(res.designs[design].eigenvalues)
    poles = control.poles(closed)
    np.testing.assert_allclose(_sorted(poles), _sorted(stored_eigs),
                               atol=1e-8 * np.abs(stored_eigs).max())  # fmt: skip
    assert -poles.real.max() == pytest.approx(float(z["decay_rate"]), rel=1e-8)


def test_the_mat_file_holds_the_same_matrices_names_and_units_as_the_npz(plan_file, tmp_path):
    path, design = plan_file
    z = np.load(export_linear(path, design, tmp_path / "d.npz"))
    m = scipy.io.loadmat(export_linear(path, design, tmp_path / "d.mat"))
    for name in (*LinearSystem.MATRICES, "D"):
        np.testing.assert_array_equal(m[name].reshape(z[name].shape), z[name])
        cells = np.vectorize(lambda c: str(np.asarray(c).item()), otypes=[str])(m[f"{name}_units"])
        np.testing.assert_array_equal(cells.reshape(z[f"{name}_units"].shape), z[f"{name}_units"])
    np.testing.assert_array_equal(z["D"], z["M"])
    for name in ("state_names", "input_names", "state_units"):
        got = [str(np.asarray(c).item()) for c in m[name].reshape(-1)]
        assert got == list(z[name])
    assert float(m["decay_rate"].item()) == float(z["decay_rate"])
    assert "A = A_open - B K" in str(m["description"].item())


def test_every_exported_unit_is_dimensionally_consistent_with_the_state_and_inputs(plan_file):
    s = linear_system(*plan_file)
    u = _units().parse_units

    def same(a, b) -> bool:
        return (1 * a).dimensionality == (1 * b).dimensionality

    x = [u(v) for v in s.state_units]
    f = [u(v) for v in s.input_units]
    q = [u(v) for v in s.coordinate_units]
    per_s = u("1/s")
    for i in range(len(x)):
        for j in range(len(x)):
            assert same(u(s.units["A"][i, j]) * x[j], x[i] * per_s), (i, j)
            assert same(u(s.units["A_open"][i, j]) * x[j], x[i] * per_s), (i, j)
        for j in range(len(f)):
            assert same(u(s.units["B"][i, j]) * f[j], x[i] * per_s), (i, j)
    for i in range(len(f)):
        for j in range(len(x)):
            assert same(u(s.units["K"][i, j]) * x[j], f[i]), (i, j)
    force = [u(v) for v in np.asarray(s.units["Kp"])[:, 0]]  # row units: N, N, N*m, joints
    for i in range(len(q)):
        qf = u(s.units["Kp"][i, 0]) * q[0]
        for j in range(len(q)):
            assert same(u(s.units["M"][i, j]) * q[j] * per_s**2, qf), (i, j)
            assert same(u(s.units["Kd"][i, j]) * q[j] * per_s, qf), (i, j)
            assert same(u(s.units["Kp"][i, j]) * q[j], qf), (i, j)
        assert same(qf, force[i] * q[0])
    assert tuple(s.input_units) == ("N", "N")  # the parallel jaw's prismatic fingers


def test_a_fixture_design_exports_no_inputs(fixture_file, tmp_path):
    path, design = fixture_file
    z = np.load(export_linear(path, design, tmp_path / "f.npz"))
    n = z["M"].shape[0]
    assert n == 3 and z["B"].shape == (6, 0) and z["K"].shape == (0, 6)
    system = linear_system(path, design)
    for name in LinearSystem.MATRICES:
        assert system.units[name].shape == getattr(system, name).shape, name
    np.testing.assert_array_equal(z["A_open"], z["A"])


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--linear", "x.txt", "--design", "{design}"], "must end in .npz"),
        (["--linear", "x.npz"], "needs --design"),
        ([], "give --csv DIR"),
        (["--linear", "x.npz", "--design", "nope"], "no design 'nope'"),
    ],
)
def test_bad_linear_export_arguments_exit_2_with_one_line(plan_file, tmp_path, monkeypatch,
                                                          capsys, argv, needle):  # fmt: skip
    path, design = plan_file
    monkeypatch.chdir(tmp_path)
    argv = [a.replace("{design}", design) for a in argv]
    assert main(["export", str(path), *argv]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and needle in err, err
    assert list(tmp_path.iterdir()) == []


def test_the_cli_writes_csv_and_the_linear_model_in_one_call(plan_file, tmp_path, capsys):
    path, design = plan_file
    argv = ["export", str(path), "--csv", str(tmp_path / "csv"), "--linear",
            str(tmp_path / "lin" / "d.mat"), "--design", design]  # fmt: skip
    assert main(argv) == EXIT_OK
    printed = capsys.readouterr().out.splitlines()
    assert str(tmp_path / "lin" / "d.mat") in printed
    assert any(p.endswith("_designs.csv") for p in printed)


def _python_blocks(page: Path) -> list[str]:
    """The ``.. code-block:: python`` blocks of a reStructuredText page, dedented."""
    import textwrap

    blocks, lines = [], page.read_text(encoding="utf-8").splitlines()
    for i, line in enumerate(lines):
        if line.strip() == ".. code-block:: python":
            body = []
            for nxt in lines[i + 1 :]:
                if nxt.strip() and not nxt.startswith("   "):
                    break
                body.append(nxt)
            blocks.append(textwrap.dedent("\n".join(body)).strip() + "\n")
    return blocks


def test_the_sharing_pages_python_control_example_runs_and_finds_the_stored_decay_rate(
    plan_file, tmp_path, monkeypatch, capsys
):
    path, design = plan_file
    (block,) = [b for b in _python_blocks(ROOT / "docs" / "guide" / "sharing.rst")
                if "control.feedback" in b]  # fmt: skip
    export_linear(path, design, tmp_path / "design0.npz")
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile(block, "sharing.rst", "exec"), namespace)
    with results.open(path) as res:
        stored_rate = float(res.designs[design].decay_rate)
    assert namespace["sigma"] == pytest.approx(stored_rate, rel=1e-8)
    compliance = np.asarray(namespace["compliance"])
    kp = namespace["z"]["Kp"]  # at rest the second-order system says Kp Δq = E u
    n, ng = kp.shape[0], len(namespace["z"]["input_names"])
    expected = np.linalg.solve(kp, np.vstack([np.zeros((3, ng)), np.eye(ng)]))
    assert compliance.shape == (n, ng)
    np.testing.assert_allclose(compliance, expected, rtol=1e-8, atol=1e-12 * np.abs(expected).max())
    assert "decay rate" in capsys.readouterr().out
