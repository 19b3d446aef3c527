"""End-to-end tests of the study runner and the command line (run, show, resume, plot)."""

from __future__ import annotations

import os
import re
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest
from conftest import tiny_results_copy
from harness import compare

from codesign import results as results_io
from codesign import study
from codesign.app import run_study
from codesign.cli import main

TINY = Path(__file__).parent / "data" / "tiny_fixture.toml"
COMPARED = ("feasible", "certified", "margin", "decay_rate", "status", "message", "iterations",
            "attempts", "objective", "reach_residual", "dims", "q_g", "gains", "dn", "slopes",
            "f_n", "f_t", "tau_star")  # fmt: skip


def _tables(path):
    """Feasibility tables and stored designs, without timings."""
    out = {}
    with results_io.open(path, warn=False) as f:
        assert f.complete
        table = f.feasibility["ellipse"]
        for name in COMPARED:
            out[name] = np.asarray(getattr(table, name))
        for design_id, d in f.designs.items():
            for name in ("dims", "gains", "q", "Kp", "Kd", "D", "margin", "decay_rate"):
                out[f"{design_id}.{name}"] = np.asarray(getattr(d, name))
    return out


def _assert_same(a, b):
    assert a.keys() == b.keys()
    for key in a:
        if a[key].dtype.kind in "fc":
            np.testing.assert_array_equal(a[key], b[key], err_msg=key)
        else:
            assert (a[key] == b[key]).all(), key


WHOLE_ARM = Path(__file__).resolve().parents[1] / "studies" / "whole_arm_ellipse.toml"
SMALL_WHOLE_ARM = ("search.samples=4", "gripper.dimensions.link1_length.cells=1",
                   "maps.resolution=7", "search.refine_per_object=1")  # fmt: skip
"""The demo study cut to seconds: one cell, 4 samples; still a design and its 4 maps."""


@pytest.fixture(scope="module")
def tiny_run(tiny_results_file, tmp_path_factory):
    """This module's copy of the session's tiny run (its tests resume into it)."""
    return tiny_results_copy(tiny_results_file, tmp_path_factory.mktemp("run"))


def test_run_writes_a_complete_self_describing_file(tiny_run):
    with h5py.File(tiny_run, "r") as f:
        assert f.attrs["status"] == "complete"
        assert f.attrs["study_toml"] == TINY.read_text()
        for group in ("object", "combinations", "feasibility", "designs", "timings"):
            assert group in f, group
        missing = []

        def check(name, obj):
            if isinstance(obj, h5py.Dataset) and not {"units", "entry_units"} & set(obj.attrs):
                missing.append(name)

        f.visititems(check)
        assert not missing, missing
    with results_io.open(tiny_run) as r:
        design = r.designs["design0"]
        assert design.success and design.certified and design.decay_rate > 0
        # the stored design re-verifies from its stored matrices: eigenvalues of A
        n = design.D.shape[0]
        Dinv = np.linalg.inv(design.D)
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-Dinv @ design.Kp, -Dinv @ design.Kd]])
        np.testing.assert_allclose(-np.max(np.linalg.eigvals(A).real), design.decay_rate, rtol=1e-9)


def test_show_and_resume_of_a_complete_run_are_no_ops(tiny_run, capsys):
    before = _tables(tiny_run)
    assert main(["show", str(tiny_run)]) == 0
    assert "complete" in capsys.readouterr().out
    assert main(["show", str(tiny_run), "--design", "design0"]) == 0
    assert "margin" in capsys.readouterr().out
    assert main(["run", str(TINY), "--resume", "--output", str(tiny_run), "--quiet"]) == 0
    _assert_same(before, _tables(tiny_run))


def test_running_over_an_existing_file_without_resume_is_refused(tiny_run, capsys):
    assert main(["run", str(TINY), "--output", str(tiny_run), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert "--resume" in err and len(err.splitlines()) == 1


@pytest.mark.slow
def test_plot_writes_figures(tiny_run, tmp_path, capsys):
    assert main(["plot", str(tiny_run), "--out", str(tmp_path / "figs")]) == 0
    files = list((tmp_path / "figs").iterdir())
    assert any(p.suffix == ".png" for p in files) and any(p.suffix == ".pdf" for p in files)
    assert all(p.stat().st_size > 0 for p in files)


@pytest.mark.slow
def test_plot_writes_only_the_formats_asked_for(tiny_run, tmp_path, capsys):
    out = tmp_path / "figs"
    assert main(["plot", str(tiny_run), "--out", str(out), "--format", "svg", "--format", "png",
                 "-q"]) == 0  # fmt: skip
    files = sorted(out.iterdir())
    assert {p.suffix for p in files} == {".svg", ".png"}
    assert {p.stem for p in files if p.suffix == ".svg"} == {p.stem for p in files
                                                            if p.suffix == ".png"}  # fmt: skip
    for p in files:  # each file is what its suffix says
        magic = b"\x89PNG" if p.suffix == ".png" else b"<?xml"
        assert p.read_bytes().startswith(magic), p.name


@pytest.mark.slow
def test_killed_run_shows_and_resumes_to_the_uninterrupted_result(tiny_run, tmp_path, capsys):
    path = tmp_path / "killed.h5"
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen(
        [sys.executable, "-m", "codesign", "run", str(TINY), "--workers", "1", "--output",
         str(path)], stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, env=env,
    )  # fmt: skip
    seen, deadline = b"", time.monotonic() + 120
    try:
        while time.monotonic() < deadline:
            ready, _, _ = select.select([proc.stderr], [], [], 1.0)
            if ready:
                chunk = os.read(proc.stderr.fileno(), 4096)
                if not chunk:
                    break
                seen += chunk
                done = [int(m) for m in re.findall(rb"(\d+)/\d+ \[", seen)]
                if done and max(done) >= 8:  # the first work unit (4 combinations x 2 cells)
                    proc.send_signal(signal.SIGKILL)
                    break
    finally:
        proc.wait(timeout=60)
    assert proc.returncode == -signal.SIGKILL, seen[-500:]
    with results_io.open(path, warn=False) as f:
        assert not f.complete and f.status == "running"
    # a killed run's file is readable by show and report as it is
    assert main(["show", str(path)]) == 0
    assert "status running" in capsys.readouterr().out
    assert main(["report", str(path), "--out", str(tmp_path / "killed.html"), "--quiet"]) == 0
    assert main(["run", str(TINY), "--resume", "--workers", "1", "--quiet",
                 "--output", str(path)]) == 0  # fmt: skip
    _assert_same(_tables(tiny_run), _tables(path))


@pytest.mark.slow
@pytest.mark.xdist_group("app_run_dask")
def test_serial_process_pool_and_dask_give_identical_results(tiny_run, tmp_path):
    from dask.distributed import LocalCluster

    s = study.load(TINY)
    pool = tmp_path / "pool.h5"
    run_study(s, workers=2, output=pool)
    _assert_same(_tables(tiny_run), _tables(pool))
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:  # fmt: skip
        dask = tmp_path / "dask.h5"
        run_study(s, scheduler=cluster, output=dask)
    _assert_same(_tables(tiny_run), _tables(dask))
    assert compare(tiny_run, pool) == [] and compare(tiny_run, dask) == []  # the whole files


@pytest.mark.slow
@pytest.mark.xdist_group("app_run_pool")
def test_simulations_and_maps_on_a_pool_write_the_same_file_as_serially(tmp_path):
    sets = [a for s in SMALL_WHOLE_ARM for a in ("--set", s)]
    paths = {n: tmp_path / f"workers{n}.h5" for n in (1, 2)}
    for n, path in paths.items():
        assert main(["run", str(WHOLE_ARM), "--workers", str(n), "--quiet", "--output",
                     str(path), *sets]) == 0  # fmt: skip
    with results_io.open(paths[1], warn=False) as f:
        assert f.complete and list(f.designs) == ["design0"]
        assert sorted(f.maps) == ["design0_kpas_kdas", "design0_kpas_kdas_stable",
                                  "design0_kps_kds", "design0_kps_kds_stable"]  # fmt: skip
        assert f.designs["design0"].simulation is not None
    assert compare(paths[1], paths[2]) == []  # every dataset and attribute


@pytest.mark.slow
def test_region_map_of_a_design_contains_its_own_grasp(tiny_run, tmp_path):
    """Bloss's (1993) grasp regions for the stored gripper: with its pads fixed, the grasp
    the design was made for must be in a stable region (and stored with named axes)."""
    import shutil

    path = tmp_path / "regions.h5"
    shutil.copy(tiny_run, path)
    assert main(["map", str(path), "--design", "design0", "--axes", "s1,s2", "--res", "8",
                 "--quiet"]) == 0  # fmt: skip
    with h5py.File(path, "r") as f:
        assert f.attrs["status"] == "complete"  # adding a map does not touch the status
        g = f["regions/design0_regions"]
        combination = int(f["designs/design0"].attrs["combination"])
        i, j = f["combinations/ellipse/indices"][combination]
        assert g["feasible"][i, j]
        assert g["feasible"].dims[0][0].name.endswith("s1")
    assert main(["plot", str(path), "--out", str(tmp_path / "figs"), "--quiet"]) == 0
    assert (tmp_path / "figs" / "regions_design0_regions.png").stat().st_size > 0


def test_region_map_that_misses_the_designs_grasp_says_so(tiny_run, tmp_path, monkeypatch,
                                                           capsys):  # fmt: skip
    # a map whose every pair failed (as the design's own pair could under another
    # policy): the map verb warns, naming the pair's status, and still stores the map
    import dataclasses
    import shutil

    import codesign.app.maps as app_maps

    real = app_maps.grasp_region_map

    def failing(*args, **kwargs):
        region = real(*args, **kwargs)
        shape, status = region.feasible.shape, "Maximum_Iterations_Exceeded"
        return dataclasses.replace(region, feasible=np.zeros(shape, dtype=bool),
                                   status=np.full(shape, status))  # fmt: skip

    monkeypatch.setattr(app_maps, "grasp_region_map", failing)
    path = tmp_path / "missing.h5"
    shutil.copy(tiny_run, path)
    assert main(["map", str(path), "--design", "design0", "--axes", "s1,s2", "--res", "8",
                 "--quiet"]) == 0  # fmt: skip
    lines = capsys.readouterr().err.splitlines()  # with CasADi's warnings, one line each
    assert all(line.startswith("codesign map: warning: ") for line in lines), lines
    (line,) = [line for line in lines if "own grasp" in line]
    assert line.startswith("codesign map: warning: design0's own grasp")
    assert "Maximum_Iterations_Exceeded" in line


def _one_line_error(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    return err


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["map", "{f}", "--design", "nope", "--axes", "kpas,kdas"], "no design 'nope'"),
        (["map", "{f}", "--design", "design0", "--axes", "kpas,kdas"], "has no controller gains"),
        (["map", "{f}", "--design", "design0", "--axes", "kpas"], "two gains separated"),
        (["show", "{f}", "--design", "nope"], "no design 'nope'"),
        (["simulate", "{f}", "--design", "nope"], "no design 'nope'"),
    ],
)
def test_bad_verb_arguments_on_a_results_file_exit_2_with_one_line(tiny_run, capsys, argv,
                                                                    expected):  # fmt: skip
    argv = [a.replace("{f}", str(tiny_run)) for a in argv]
    assert main(argv) == 2
    assert expected in _one_line_error(capsys)


def test_an_internal_fault_exits_3_and_asks_for_a_report(tiny_run, capsys, monkeypatch):
    import codesign.app

    def broken(*_args, **_kwargs):
        raise TypeError("an internal fault")

    monkeypatch.setattr(codesign.app, "summary", broken)
    assert main(["show", str(tiny_run)]) == 3
    err = _one_line_error(capsys)  # one line; the traceback only under --debug
    assert "TypeError: an internal fault" in err and "bug" in err and "report" in err
    assert main(["--debug", "show", str(tiny_run)]) == 3
    err = capsys.readouterr().err
    assert "Traceback" in err and "TypeError: an internal fault" in err


def test_resume_refuses_a_changed_study_and_names_what_changed(tiny_run, tmp_path, capsys):
    path = tmp_path / "copy.h5"
    path.write_bytes(tiny_run.read_bytes())
    argv = ["run", str(TINY), "--resume", "--quiet", "--output", str(path),
            "--set", "control.margin_min=0.01"]  # fmt: skip
    assert main(argv) == 2
    err = _one_line_error(capsys)
    assert "the study changed" in err and "control.margin_min" in err and "--force-resume" in err
    before = path.read_bytes()
    assert main([*argv, "--force-resume"]) == 0  # a complete file is left as it is
    assert path.read_bytes() == before


def test_a_new_run_never_truncates_an_existing_file(tiny_run, tmp_path, capsys):
    from codesign.results import ResultsWriter

    path = tmp_path / "taken.h5"
    path.write_bytes(tiny_run.read_bytes())
    with pytest.raises(FileExistsError):
        ResultsWriter(path, TINY.read_text(), "tiny")
    assert path.read_bytes() == tiny_run.read_bytes()
