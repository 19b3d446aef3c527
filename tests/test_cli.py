"""Tests of codesign.cli: help on every verb, `check` on the shipped studies, exit codes."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from codesign import __version__
from codesign.cli import EXIT_BAD_INPUT, EXIT_INFEASIBLE, EXIT_OK, build_parser, main

ROOT = Path(__file__).resolve().parents[1]
STUDIES = sorted((ROOT / "studies").glob("*.toml"))


def _verbs() -> list[str]:
    """The verbs the parser knows, read from argparse itself."""
    parser = build_parser()
    (action,) = [a for a in parser._actions if a.dest == "verb"]
    return sorted(action.choices)


def test_exit_codes_are_the_documented_ones():
    assert (EXIT_OK, EXIT_INFEASIBLE, EXIT_BAD_INPUT) == (0, 1, 2)


def test_top_level_help_exits_0_and_lists_every_verb(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: codesign")
    for verb in _verbs():
        assert verb in out


@pytest.mark.parametrize("verb", _verbs())
def test_help_on_every_verb_exits_0(verb, capsys):
    assert main([verb, "--help"]) == 0
    assert capsys.readouterr().out.startswith(f"usage: codesign {verb}")


def test_version_prints_the_package_version(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"codesign {__version__}"


@pytest.mark.parametrize("argv", [[], ["frobnicate"], ["check"]], ids=["none", "unknown", "bare"])
def test_usage_errors_exit_2(argv, capsys):
    assert main(argv) == 2
    assert "usage: codesign" in capsys.readouterr().err


def test_check_on_all_shipped_studies_returns_0(capsys):
    assert STUDIES
    assert main(["check", *map(str, STUDIES)]) == 0
    out, err = capsys.readouterr()
    # no warning about the studies themselves (a results file left by `make demo` is noted)
    assert all("results file" in line and "exists" in line for line in err.splitlines()), err
    lines = out.splitlines()
    assert len(lines) == len(STUDIES)
    for line, path in zip(lines, STUDIES, strict=True):
        assert line.startswith(f"ok: {path} (")
    assert "topology whole_arm_2r" in out and "3 objects" in out


def test_check_quiet_prints_nothing_on_success(capsys):
    assert main(["check", "--quiet", str(STUDIES[0])]) == 0
    assert capsys.readouterr() == ("", "")


def test_check_reports_each_file_and_fails_if_any_is_bad(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[object]\nshape = 'circle'\n")
    missing = tmp_path / "missing.toml"
    assert main(["check", str(STUDIES[0]), str(bad), str(missing)]) == 2
    out, err = capsys.readouterr()
    assert out.startswith(f"ok: {STUDIES[0]}")
    errors = err.splitlines()
    assert len(errors) == 2
    assert errors[0].startswith(f"codesign check: error: {bad}: ")
    assert errors[1] == f"codesign check: error: {missing}: study file not found"


def test_python_dash_m_codesign_runs_the_cli():
    done = subprocess.run(
        [sys.executable, "-m", "codesign", "check", str(STUDIES[0])],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("ok: ")


# ---- one-line usage errors, --debug, --trust ----


@pytest.mark.parametrize(
    "argv",
    [[], ["frobnicate"], ["check"], ["map", "x.h5", "--design", "d", "--res", "0"]],
    ids=["none", "unknown", "bare", "typed"],
)
def test_usage_errors_are_one_line_with_the_usage(argv, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1
    assert ": error: " in err and "usage: codesign" in err


def test_debug_is_accepted_before_and_after_the_verb(capsys):
    assert main(["--debug", "check", "--quiet", str(STUDIES[0])]) == 0
    assert main(["check", "--debug", "--quiet", str(STUDIES[0])]) == 0
    assert capsys.readouterr() == ("", "")


@pytest.mark.parametrize("verb", ["show", "plot", "map", "simulate", "report"])
def test_the_read_verbs_offer_trust(verb, capsys):
    assert main([verb, "--help"]) == 0
    assert "--trust" in capsys.readouterr().out


def test_check_warns_that_a_topology_module_runs(tmp_path, capsys):
    (tmp_path / "jaw.py").write_text("from gripper_topologies.parallel_jaw import build\n")
    study_path = tmp_path / "with_module.toml"
    study_path.write_text(
        "[object]\nshape = 'circle'\nr = 0.04\npose = [0.0, 0.12, 0.0]\nmass = 0.2\n\n"
        "[contact]\nG = 1e6\nnu = 0.45\nmu = 0.6\nf_min = 1.0\nf_max = 20.0\n\n"
        "[gripper]\ntopology = 'jaw.py'\n"
    )
    assert main(["check", str(study_path)]) == 0
    out, err = capsys.readouterr()
    assert out.startswith(f"ok: {study_path}")
    (line,) = err.splitlines()
    assert line.startswith(f"codesign check: warning: {study_path}: gripper.topology is the")
    assert "jaw.py" in line and "with your rights" in line


# ---- simulate --t-end ----


@pytest.mark.parametrize("value", ["0", "-1", "nan", "inf", "ten"])
def test_simulate_rejects_a_non_positive_t_end(value, capsys):
    # the option is checked before the file is opened: no file needed
    assert main(["simulate", "missing.h5", "--design", "design0", "--t-end", value]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1, err
    assert "--t-end" in err and repr(value) in err and "Traceback" not in err


def test_simulate_t_end_option_sets_the_horizon(monkeypatch, capsys):
    import codesign.app
    import codesign.app.stored
    from codesign.stability import SimulationResult

    seen = {}

    def fake(path, design_id, perturbation=0.01, *, t_end=None, trust=None):
        seen.update(path=str(path), design=design_id, t_end=t_end)
        t = np.linspace(0.0, t_end, 5)
        z = np.zeros((5, 1))
        return SimulationResult(t=t, q=z, qd=z, dn=np.ones((5, 1)), slipping=z > 0,
                                verdict="inconclusive", rate=0.2, predicted_rate=0.18,
                                perturbation=np.zeros(1), success=True, message="ok",
                                wall_time=0.1, horizon_needed=16.7,
                                reason="0.25 s simulated of the 16.7 s needed")  # fmt: skip

    monkeypatch.setattr(codesign.app, "simulate_design", fake)
    monkeypatch.setattr(codesign.app.stored, "check_trust", lambda path: None)  # no file here
    assert main(["simulate", "f.h5", "--design", "design0", "--t-end", "0.25"]) == 0
    assert seen == {"path": "f.h5", "design": "design0", "t_end": 0.25}
    out = capsys.readouterr().out
    assert out.startswith("design0: inconclusive (0.25 s simulated of the 16.7 s needed)")
    assert "0.25 s of the 16.7 s needed simulated" in out


def test_simulate_help_documents_t_end(capsys):
    assert main(["simulate", "--help"]) == 0
    out = capsys.readouterr().out
    assert "--t-end SECONDS" in out and "inconclusive" in out


@pytest.fixture(scope="module")
def gain_results(tmp_path_factory) -> Path:
    """A results file with one designed whole-arm grasp (as tests/test_app_figures.py writes it)."""
    from test_app_figures import _write
    from test_seed000 import CELL_HI, CELL_LO, _whole_arm

    from codesign.nlp import NLPOptions, build_nlp

    model, problem, comb = _whole_arm()
    result = build_nlp(problem, NLPOptions(stability="criterion", omega0=900.0)).solve(
        comb, CELL_LO, CELL_HI
    )
    assert result.success, result.message
    return _write(tmp_path_factory.mktemp("cli_maps") / "whole_arm.h5", (model, comb, result))


@pytest.mark.slow
def test_map_colour_is_stored_for_the_figure_and_drawn_with_a_labelled_colourbar(
    gain_results, tmp_path, capsys
):
    import tomllib

    from codesign import plots, results
    from codesign.app import figures

    path = tmp_path / "copy.h5"
    path.write_bytes(gain_results.read_bytes())
    argv = ["map", str(path), "--design", "best", "--axes", "kpas,kdas", "--res", "21"]
    assert main([*argv, "--colour", "decay", "--frame", "stable"]) == EXIT_OK
    assert main(argv) == EXIT_OK  # the default: the regions, as before
    with results.open(path) as res:
        decay, plain = res.maps["best_kpas_kdas_stable"], res.maps["best_kpas_kdas"]
        assert decay.attrs["colour"] == "decay" and plain.attrs["colour"] == "region"
        assert figures.map_colour(res.maps["best_kps_kds"]) == "region"  # no attribute
        gmap = figures.gain_map_from_view(decay)
        fig = plots.plot_gain_section(gmap, colour=figures.map_colour(decay))
    # the bounds the map records are the study's own [control] limits
    with open(ROOT / "studies" / "whole_arm_ellipse.toml", "rb") as fh:
        control = tomllib.load(fh)["control"]
    kpas, kdas = control["kpas_max"], control["kdas_max"]
    assert gmap.bounds == ((-kpas, kpas), (-kdas, kdas))
    ax, bar = fig.axes
    assert bar.get_xlabel() == "exact decay rate σ [1/s]"
    # the frame ends at most a tenth of the bounds' width (2 kpas_max, 2 kdas_max) beyond them
    assert ax.get_xlim()[1] <= 1.2 * kpas and ax.get_ylim()[1] <= 1.2 * kdas
    with results.open(path) as res:
        certified = figures.gain_map_from_view(res.maps["best_kpas_kdas"])
    assert certified.framing is not None and certified.range_sources
    assert certified.framing.crop[1] < 1.0  # this design's kdas is cropped: read back, it is
    texts = [t.get_text() for t in plots.plot_gain_section(certified).axes[0].texts]
    assert any("kdas cropped to" in t for t in texts)  # stated in the figure
    capsys.readouterr()
    assert main([*argv, "--colour", "rainbow"]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "'region', 'margin', 'decay'" in err
    argv = ["map", str(path), "--design", "best", "--axes", "s1,s2", "--colour", "margin"]
    assert main(argv) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "--colour colours a gain map" in err
