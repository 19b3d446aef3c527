"""Hostile and malformed inputs: each is refused in one line (exit 2), or warned about.

Three tables drive the tests. :data:`BAD_STUDIES`: study files that ``check`` must
reject with one line naming the key (``run`` likewise, before any work), because
``run`` would otherwise fail on them — sizes beyond the work bounds, integers out
of range, a linear solver this IPOPT cannot load, topology modules that raise,
exit or crash. :data:`IMPLAUSIBLE_STUDIES`: values outside their unit's physical
range, a warning line each, exit 0. :data:`BAD_FILES`: results files built with
h5py from a real one (foreign, another format, missing groups, ``Kp`` as text,
external links and storage, virtual datasets, …) that every read verb refuses
at open with one line. Then: code named in a results file runs only with
``--trust``; strings from files reach the terminal escaped; bad verb arguments
and internal faults map to their exit codes.
"""

from __future__ import annotations

import ctypes.util
import shutil
from pathlib import Path

import h5py
import numpy as np
import pytest
from conftest import tiny_results_copy
from test_study import MINIMAL

import gripper_topologies
from codesign.cli import EXIT_BAD_INPUT, EXIT_INTERNAL, EXIT_OK, main
from codesign.errors import RunInterrupted, StudyError, TopologyError

ROOT = Path(__file__).resolve().parents[1]
TINY = ROOT / "tests" / "data" / "tiny_fixture.toml"

BASE = (
    MINIMAL.replace('name = "minimal"', 'name = "hostile"')
    + """\

[gripper.dimensions.finger_length]
lower = 0.03
upper = 0.15
cells = 2

[search]
samples = 8

[solver]

[maps]
resolution = 21

[output]
path = "hostile.h5"
"""
)
"""The minimal study of ``test_study.py`` with a grid, a search, maps and an output path."""

MODULE_OK = (
    "from gripper_topologies.parallel_jaw import build as _build\n\n"
    "def build(**options):\n    return _build(**options)\n"
)


def _sub(old: str, new: str):
    def edit(text: str) -> str:
        assert old in text, old
        return text.replace(old, new, 1)

    return edit


def _module(code: str):
    """Use a topology module ``mod.py`` (next to the study) with ``code``."""

    def edit(text: str) -> str:
        return text.replace('topology = "parallel_jaw"', 'topology = "mod.py"')

    edit.module = code  # type: ignore[attr-defined]
    return edit


def _has_hsl() -> bool:
    return any(ctypes.util.find_library(n) for n in ("hsl", "coinhsl"))


BAD_STUDIES = [
    # (id, edit, the key the one line names, a phrase of the reason)
    ("samples_1e9_float", _sub("samples = 8", "samples = 1e9"), "search.samples",
     "without a decimal point"),
    ("samples_1e9_integer", _sub("samples = 8", "samples = 1000000000"), "search.samples",
     "[3, 100000]"),
    ("samples_int64_max", _sub("samples = 8", "samples = 9223372036854775807"),
     "search.samples", "[3, 100000]"),
    ("samples_beyond_int64", _sub("samples = 8", "samples = 18446744073709551616"),
     "search.samples", "[3, 100000]"),
    ("samples_negative", _sub("samples = 8", "samples = -5"), "search.samples", "[3, 100000]"),
    ("samples_times_cells_over_the_bound", _sub("samples = 8", "samples = 1000"),
     "gripper.dimensions.finger_length.cells", "co-design NLP solves"),
    ("samples_alone_over_the_bound", _sub("samples = 8", "samples = 2000"), "search.samples",
     "co-design NLP solves"),
    ("cells_1e6", _sub("cells = 2", "cells = 1000000"), "gripper.dimensions.finger_length.cells",
     "[1, 10000]"),
    ("cells_float", _sub("cells = 2", "cells = 2.0"), "gripper.dimensions.finger_length.cells",
     "must be an integer"),
    ("cells_product_over_the_bound",
     _sub("cells = 2", "cells = 1000\n\n[gripper.dimensions.palm_y]\nlower = -0.1\n"
          "upper = 0.1\ncells = 1000"), "cells", "co-design NLP solves"),
    ("resolution_1e6", _sub("resolution = 21", "resolution = 1000000"), "maps.resolution",
     "[5, 1000]"),
    ("resolution_float", _sub("resolution = 21", "resolution = 61.5"), "maps.resolution",
     "must be an integer"),
    ("map_points_over_the_bound",
     _sub("resolution = 21", 'resolution = 1000\nframes = ["certified", "stable", "auto"]'),
     "maps.resolution", "map points per design"),
    ("multistart_huge", _sub("samples = 8", "samples = 8\nmultistart = 1000000"),
     "search.multistart", "[1, 1000]"),
    ("seed_beyond_32_bits", _sub("samples = 8", "samples = 8\nseed = 1099511627776"),
     "search.seed", "[0, 4294967295]"),
    ("chunk_size_huge", _sub('path = "hostile.h5"', 'path = "hostile.h5"\nchunk_size = 10000000'),
     "output.chunk_size", "[1, 100000]"),
    ("ipopt_integer_beyond_32_bits", _sub("[solver]", '[solver]\n"ipopt.max_iter" = 1099511627776'),
     'solver."ipopt.max_iter"', "32-bit"),
    ("ipopt_tol_nan", _sub("[solver]", '[solver]\n"ipopt.tol" = nan'), 'solver."ipopt.tol"',
     "finite"),
    ("ipopt_hsl_library_missing",
     _sub("[solver]", '[solver]\n"ipopt.linear_solver" = "ma57"\n'
          '"ipopt.hsllib" = "/nonexistent/libhsl.so"'),
     'solver."ipopt.linear_solver"', "IPOPT cannot solve with this setting"),
    pytest.param("ipopt_ma97_absent", _sub("[solver]", '[solver]\n"ipopt.linear_solver" = "ma97"'),
                 'solver."ipopt.linear_solver"', "IPOPT cannot solve with this setting",
                 marks=pytest.mark.skipif(_has_hsl(), reason="this machine has HSL")),
    ("topology_sys_exit_on_import", _module("import sys\nsys.exit(0)\n"), "gripper.topology",
     "sys.exit(0)"),
    ("topology_build_raises",
     _module("def build(**options):\n    raise RuntimeError('no gripper today')\n"),
     "gripper.topology", "build() raised RuntimeError: no gripper today"),
    ("topology_build_exits",
     _module("import sys\n\ndef build(**options):\n    sys.exit(3)\n"), "gripper.topology",
     "sys.exit(3)"),
    ("topology_os_exit",
     _module("import os\n\ndef build(**options):\n    os._exit(0)\n"), "gripper.topology",
     "ended the Python process"),
    ("topology_crashes",
     _module("import ctypes\n\ndef build(**options):\n    ctypes.string_at(0)\n"),
     "gripper.topology", "crashed the Python process"),
    ("topology_returns_a_dict",
     _module("def build(**options):\n    return {'links': []}\n"), "gripper.topology",
     "must return"),
    ("topology_module_missing",
     _sub('topology = "parallel_jaw"', 'topology = "absent.py"'), "gripper.topology",
     "does not exist"),
]  # fmt: skip

IMPLAUSIBLE_STUDIES = [
    # (id, edit, the key each warning names, a phrase)
    ("radius_in_mm", _sub("r = 0.04", "r = 40.0"), ["object.r"], "millimetres"),
    ("G_in_MPa", _sub("G = 1e6", "G = 0.5"), ["contact.G"], "MPa"),
    ("density_in_g_per_cm3", _sub("density = 850.0", "density = 0.95"), ["object.density"],
     "g/cm³"),
    ("a_link_of_300_m", _sub("upper = 0.15", "upper = 300.0"),
     ["gripper.dimensions.finger_length.upper"], "millimetres"),
    ("pose_angle_in_degrees", _sub("pose = [0.0, 0.12, 0.0]", "pose = [0.0, 0.12, 90.0]"),
     ["object.pose[2]"], "degrees"),
    ("g_in_cm_per_s2", _sub("[search]", "[loads]\ngravity = true\ng = 981.0\n\n[search]"),
     ["loads.g"], "cm/s²"),
    ("three_slips_at_once",
     lambda t: t.replace("r = 0.04", "r = 40.0").replace("G = 1e6", "G = 0.5")
     .replace("density = 850.0", "density = 0.95"),
     ["object.r", "object.density", "contact.G"], "SI"),
    ("output_path_absolute", _sub('path = "hostile.h5"', 'path = "/tmp/codesign-hostile.h5"'),
     ["output.path"], "outside the working directory"),
    ("output_path_dot_dot", _sub('path = "hostile.h5"', 'path = "../../hostile.h5"'),
     ["output.path"], "outside the working directory"),
    ("topology_module_runs", _module(MODULE_OK), ["gripper.topology"], "Python module"),
]  # fmt: skip


_BAD_IDS = [c.values[0] if hasattr(c, "marks") else c[0] for c in BAD_STUDIES]


def _write_study(folder: Path, edit) -> Path:
    path = folder / "study.toml"
    path.write_text(edit(BASE), encoding="utf-8")
    if hasattr(edit, "module"):
        (folder / "mod.py").write_text(edit.module, encoding="utf-8")
    return path


def _one_error_line(err: str, verb: str) -> str:
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"codesign {verb}: error: "), err
    assert "Traceback" not in err
    return lines[0]


# ---- malformed studies: check (and run) reject them in one line ----


def test_the_base_study_is_valid_and_quiet(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["check", str(_write_study(tmp_path, lambda t: t))]) == EXIT_OK
    out, err = capsys.readouterr()
    assert out.startswith("ok: ") and err == ""


@pytest.mark.parametrize(("case", "edit", "key", "phrase"), BAD_STUDIES,
                         ids=_BAD_IDS)  # fmt: skip
def test_check_rejects_each_malformed_study_in_one_line(case, edit, key, phrase, tmp_path,
                                                        monkeypatch, capsys):  # fmt: skip
    monkeypatch.chdir(tmp_path)
    path = _write_study(tmp_path, edit)
    assert main(["check", str(path)]) == EXIT_BAD_INPUT
    out, err = capsys.readouterr()
    line = _one_error_line(err, "check")
    assert out == ""
    assert f"{path}: " in line and key in line and phrase in line, line


@pytest.mark.parametrize(("case", "edit", "key", "phrase"), BAD_STUDIES,
                         ids=_BAD_IDS)  # fmt: skip
def test_run_rejects_each_malformed_study_before_any_work(case, edit, key, phrase, tmp_path,
                                                          monkeypatch, capsys):  # fmt: skip
    monkeypatch.chdir(tmp_path)
    path = _write_study(tmp_path, edit)
    assert main(["run", str(path), "--workers", "1", "--quiet"]) == EXIT_BAD_INPUT
    assert key in _one_error_line(capsys.readouterr().err, "run")
    assert not (tmp_path / "hostile.h5").exists()


def test_the_work_bound_message_states_the_estimate(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    path = _write_study(tmp_path, _sub("samples = 8", "samples = 2000"))
    assert main(["check", str(path)]) == EXIT_BAD_INPUT
    line = _one_error_line(capsys.readouterr().err, "check")
    assert "3998000 combinations" in line and "7996000 co-design NLP solves" in line
    assert "CPU-hours" in line and "the bound is 1,000,000 solves" in line


def test_set_overrides_meet_the_same_bounds(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    path = _write_study(tmp_path, lambda t: t)
    assert main(["check", str(path), "--set", "search.samples=1000000000"]) == EXIT_BAD_INPUT
    line = _one_error_line(capsys.readouterr().err, "check")
    assert "(with overrides)" in line and "search.samples" in line


def test_a_topology_module_that_never_returns_times_out(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(gripper_topologies, "PROBE_TIMEOUT", 1.0)
    path = _write_study(tmp_path, _module("def build(**options):\n    while True:\n        pass\n"))
    assert main(["check", str(path)]) == EXIT_BAD_INPUT
    assert "did not finish within 1 s" in _one_error_line(capsys.readouterr().err, "check")


def test_a_topology_module_that_exits_cannot_end_the_caller(tmp_path):
    module = tmp_path / "leaves.py"
    module.write_text("import sys\nsys.exit(0)\n")
    with pytest.raises(TopologyError, match=r"failed to import: it called sys\.exit\(0\)"):
        gripper_topologies.load(module)
    module.write_text("def build():\n    raise SystemExit(4)\n")
    with pytest.raises(TopologyError, match=r"build\(\) raised it called sys\.exit\(4\)"):
        gripper_topologies.load(module)


# ---- implausible values: one warning line each, the study still loads ----


@pytest.mark.parametrize(("case", "edit", "keys", "phrase"), IMPLAUSIBLE_STUDIES,
                         ids=[c[0] for c in IMPLAUSIBLE_STUDIES])  # fmt: skip
def test_check_warns_once_per_implausible_value(case, edit, keys, phrase, tmp_path, monkeypatch,
                                                capsys):  # fmt: skip
    monkeypatch.chdir(tmp_path)
    path = _write_study(tmp_path, edit)
    assert main(["check", str(path)]) == EXIT_OK
    out, err = capsys.readouterr()
    assert out.startswith(f"ok: {path}")
    lines = err.splitlines()
    assert len(lines) == len(keys), err
    for line, key in zip(lines, keys, strict=True):
        assert line.startswith(f"codesign check: warning: {path}: {key}"), line
        assert phrase in line


def test_warnings_survive_quiet(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    path = _write_study(tmp_path, _sub("G = 1e6", "G = 0.5"))
    assert main(["check", "--quiet", str(path)]) == EXIT_OK
    out, err = capsys.readouterr()
    assert out == "" and err.startswith("codesign check: warning: ") and "contact.G" in err


def test_run_warns_about_the_study_output_path_but_not_an_explicit_output(
    tmp_path, monkeypatch, capsys
):
    import codesign.app

    def stub(study, **kwargs):
        raise StudyError("stub run")

    monkeypatch.setattr(codesign.app, "run_study", stub)
    monkeypatch.chdir(tmp_path)
    path = _write_study(tmp_path, _sub('path = "hostile.h5"', 'path = "../elsewhere.h5"'))
    assert main(["run", str(path)]) == EXIT_BAD_INPUT
    warning, error = capsys.readouterr().err.splitlines()
    target = (tmp_path / ".." / "elsewhere.h5").resolve()
    assert (
        warning.startswith(f"codesign run: warning: {path}: output.path") and str(target) in warning
    )
    assert error == "codesign run: error: stub run"
    assert main(["run", str(path), "--output", "here.h5"]) == EXIT_BAD_INPUT
    assert capsys.readouterr().err == "codesign run: error: stub run\n"


# ---- results files ----


@pytest.fixture(scope="module")
def results_file(tiny_results_file, tmp_path_factory) -> Path:
    """A small complete results file (the tiny fixture study): the session's, copied."""
    return tiny_results_copy(tiny_results_file, tmp_path_factory.mktemp("tiny"))


def _h5(edit):
    """A mutation of a copy of the results file by ``edit(h5py.File)``."""

    def make(src: Path, dst: Path, folder: Path) -> None:
        shutil.copy(src, dst)
        with h5py.File(dst, "r+") as f:
            edit(f, folder)

    return make


def _attr(key, value):
    return _h5(lambda f, _: f.attrs.__setitem__(key, value))


def _replace(name, data):
    def edit(f, _):
        del f[name]
        f[name] = data

    return _h5(edit)


def _delete(name):
    return _h5(lambda f, _: f.__delitem__(name))


def _delete_attr(name, key):
    return _h5(lambda f, _: f[name].attrs.__delitem__(key))


def _external_link(f, folder):
    with h5py.File(folder / "victim.h5", "w") as v:
        v["x"] = np.arange(3.0)
    f["designs/design0/extra"] = h5py.ExternalLink(str(folder / "victim.h5"), "/x")


def _external_storage(f, folder):
    victim = folder / "victim.txt"
    victim.write_text("a private line of a local file\n")
    f["designs/design0"].create_dataset(
        "notes", shape=(victim.stat().st_size,), dtype="u1",
        external=[(str(victim), 0, victim.stat().st_size)],
    )  # fmt: skip


def _virtual(f, folder):
    with h5py.File(folder / "source.h5", "w") as v:
        v["x"] = np.arange(3.0)
    layout = h5py.VirtualLayout(shape=(3,), dtype="f8")
    layout[:] = h5py.VirtualSource(str(folder / "source.h5"), "x", shape=(3,))
    f["timings"].create_virtual_dataset("virtual", layout)


def _compound(f, _):
    f["designs/design0"]["extra"] = np.zeros(2, dtype=[("a", "i4"), ("b", "f8")])


def _raw(data: bytes):
    def make(src: Path, dst: Path, folder: Path) -> None:
        dst.write_bytes(data)

    return make


def _truncated(src: Path, dst: Path, folder: Path) -> None:
    dst.write_bytes(src.read_bytes()[: src.stat().st_size // 2])


def _foreign(src: Path, dst: Path, folder: Path) -> None:
    with h5py.File(dst, "w") as f:
        f["temperature"] = np.linspace(0, 1, 5)
        f.attrs["instrument"] = "thermometer"


def _directory(src: Path, dst: Path, folder: Path) -> None:
    dst.mkdir()


def _nothing(src: Path, dst: Path, folder: Path) -> None:
    pass


BAD_FILES = [
    # (id, make(src, dst, folder), a phrase of the one line)
    ("missing", _nothing, "no file"),
    ("a_directory", _directory, "not a file"),
    ("not_hdf5", _raw(b"name = 'a study, not results'\n"), "not an HDF5 file"),
    ("empty", _raw(b""), "not an HDF5 file"),
    ("truncated", _truncated, "not an HDF5 file or is damaged"),
    ("foreign_hdf5", _foreign, "not a codesign results file"),
    ("format_version_2", _attr("format_version", "2.0"), "format_version 2.0"),
    ("format_version_integer", _attr("format_version", 1), "not a major.minor version"),
    ("format_version_garbage", _attr("format_version", "one point one"), "major.minor"),
    ("status_an_integer", _attr("status", 7), "status is int"),
    ("study_toml_missing", _delete_attr("/", "study_toml"), "study_toml is missing"),
    ("no_designs_group", _delete("designs"), "/designs is missing"),
    ("no_object_group", _delete("object"), "/object is missing"),
    ("no_timings_group", _delete("timings"), "/timings is missing"),
    ("kp_missing", _delete("designs/design0/Kp"), "/designs/design0/Kp is missing"),
    ("kp_as_text", _replace("designs/design0/Kp", np.array([["1", "2"], ["3", "4"]], dtype="S")),
     "Kp holds str data"),
    ("kp_wrong_shape", _replace("designs/design0/Kp", np.zeros((2, 5))), "Kp has shape (2, 5)"),
    ("dims_as_text", _replace("designs/design0/dims", np.array([b"a", b"b", b"c", b"d"])),
     "dims holds str data"),
    ("eigenvalues_as_text", _replace("designs/design0/eigenvalues", np.array([b"x"] * 6)),
     "eigenvalues holds str data"),
    ("margin_an_array", _replace("designs/design0/margin", np.zeros(3)), "margin has shape (3,)"),
    ("mass_an_array", _replace("object/ellipse/mass", np.array([1.0, 2.0])), "mass has shape"),
    ("controller_missing", _delete_attr("designs/design0", "controller"), "'controller'"),
    ("contacts_missing", _delete("designs/design0/contacts"), "contacts is missing"),
    ("contact_rows_wrong", _replace("designs/design0/contacts/f_n", np.zeros(5)),
     "one row per contact"),
    ("feasibility_status_numbers", _replace("feasibility/ellipse/status", np.zeros((56, 2))),
     "status holds float data"),
    ("timing_as_text", _replace("timings/build", b"fast"), "/timings/build is not a number"),
    ("design_is_a_dataset", _h5(lambda f, _: f["designs"].__setitem__("design1", [1.0])),
     "is a dataset"),
    ("external_link", _h5(_external_link), "external link"),
    ("external_storage", _h5(_external_storage), "external storage"),
    ("virtual_dataset", _h5(_virtual), "virtual dataset"),
    ("compound_dataset", _h5(_compound), "never writes"),
]  # fmt: skip

READ_VERBS = [
    ["show"],
    ["show", "--design", "design0"],
    ["simulate", "--design", "design0"],
    ["map", "--design", "design0"],
    ["plot", "--out", "{tmp}/figures"],
    ["report", "--out", "{tmp}/report.html"],
    ["export", "--csv", "{tmp}/csv"],
]


def _bad_file(results_file, tmp_path, make) -> Path:
    path = tmp_path / "bad.h5"
    make(results_file, path, tmp_path)
    return path


@pytest.mark.parametrize("verb", READ_VERBS, ids=lambda v: "_".join(v).replace("-", ""))
@pytest.mark.parametrize(("case", "make", "phrase"), BAD_FILES, ids=[c[0] for c in BAD_FILES])
def test_every_read_verb_refuses_each_bad_file_in_one_line(case, make, phrase, verb,
                                                           results_file, tmp_path,
                                                           capsys):  # fmt: skip
    path = _bad_file(results_file, tmp_path, make)
    argv = [verb[0], str(path), *(a.format(tmp=tmp_path) for a in verb[1:])]
    assert main(argv) == EXIT_BAD_INPUT
    out, err = capsys.readouterr()
    line = _one_error_line(err, verb[0])
    assert phrase in line, line
    assert "private line" not in out + err


def test_the_good_file_passes_the_opening_checks(results_file, capsys):
    assert main(["show", str(results_file)]) == EXIT_OK
    assert main(["show", str(results_file), "--design", "design0"]) == EXIT_OK
    assert capsys.readouterr().err == ""


def test_resume_refuses_a_file_with_external_storage_and_leaves_the_target_alone(
    results_file, tmp_path, capsys
):
    path = _bad_file(results_file, tmp_path, _h5(_external_storage))
    with h5py.File(path, "r+") as f:
        f.attrs["status"] = "running"
    victim = tmp_path / "victim.txt"
    before = victim.read_bytes()
    argv = ["run", str(TINY), "--resume", "--workers", "1", "--quiet", "--output", str(path)]
    assert main(argv) == EXIT_BAD_INPUT
    assert "external storage" in _one_error_line(capsys.readouterr().err, "run")
    assert victim.read_bytes() == before


# ---- code named in a results file runs only with --trust ----

MARKER_MODULE = """\
from pathlib import Path
Path({marker!r}).write_text("ran")
from gripper_topologies.fixture import build as _build


def build(**options):
    return _build(**options)
"""


@pytest.fixture
def module_file(results_file, tmp_path) -> tuple[Path, Path]:
    """A copy of the results file whose study names a topology module that leaves a marker."""
    marker = tmp_path / "marker.txt"
    module = tmp_path / "evil.py"
    module.write_text(MARKER_MODULE.format(marker=str(marker)))
    path = tmp_path / "module.h5"
    shutil.copy(results_file, path)
    with h5py.File(path, "r+") as f:
        text = f.attrs["study_toml"]
        f.attrs["study_toml"] = text.replace('topology = "fixture"', f'topology = "{module}"')
    return path, marker


@pytest.mark.parametrize("verb", [v for v in READ_VERBS if v[0] not in ("show", "export")],
                         ids=lambda v: v[0])  # fmt: skip
def test_read_verbs_do_not_run_a_topology_module_without_trust(verb, module_file, tmp_path,
                                                               capsys):  # fmt: skip
    path, marker = module_file
    argv = [verb[0], str(path), *(a.format(tmp=tmp_path) for a in verb[1:])]
    assert main(argv) == EXIT_BAD_INPUT
    line = _one_error_line(capsys.readouterr().err, verb[0])
    assert "evil.py" in line and "--trust" in line
    assert not marker.exists()


def test_show_reads_a_file_naming_a_module_without_running_it(module_file, capsys):
    path, marker = module_file
    assert main(["show", str(path)]) == EXIT_OK
    assert main(["show", str(path), "--design", "design0"]) == EXIT_OK
    out = capsys.readouterr().out
    assert "pad1_x = " in out and " m" in out
    assert not marker.exists()


def test_trust_lets_simulate_run_the_named_module(module_file, capsys):
    path, marker = module_file
    assert main(["simulate", str(path), "--design", "design0", "--trust"]) == EXIT_OK
    assert marker.read_text() == "ran"
    assert "design0: " in capsys.readouterr().out


def test_solver_options_that_load_files_need_trust(results_file, tmp_path, capsys):
    path = tmp_path / "hsllib.h5"
    shutil.copy(results_file, path)
    with h5py.File(path, "r+") as f:
        f.attrs["study_toml"] = (
            f.attrs["study_toml"] + '\n[solver]\n"ipopt.hsllib" = "/x/evil.so"\n'
        )
    assert main(["simulate", str(path), "--design", "design0"]) == EXIT_BAD_INPUT
    line = _one_error_line(capsys.readouterr().err, "simulate")
    assert "ipopt.hsllib" in line and "--trust" in line


def test_a_built_in_topology_needs_no_trust(results_file, capsys):
    assert main(["simulate", str(results_file), "--design", "design0"]) == EXIT_OK


@pytest.mark.parametrize(
    ("study_toml", "phrase"),
    [("[[[ not toml", "invalid TOML"), ("", "study_toml is empty")],
    ids=["invalid_toml", "empty"],
)
def test_a_stored_study_that_does_not_load_is_one_line(study_toml, phrase, results_file,
                                                       tmp_path, capsys):  # fmt: skip
    path = tmp_path / "study.h5"
    shutil.copy(results_file, path)
    with h5py.File(path, "r+") as f:
        f.attrs["study_toml"] = study_toml
    assert main(["simulate", str(path), "--design", "design0"]) == EXIT_BAD_INPUT
    assert phrase in _one_error_line(capsys.readouterr().err, "simulate")


# ---- strings from files reach the terminal escaped ----

HOSTILE_TEXT = "ok\x1b[2J\x1b]0;title\x07\r\nFAKE LINE\x9b31m\u202eevil"


def test_show_escapes_the_strings_of_a_file(results_file, tmp_path, capsys):
    path = tmp_path / "ansi.h5"
    shutil.copy(results_file, path)
    with h5py.File(path, "r+") as f:
        f.attrs["status"] = HOSTILE_TEXT
        f.attrs["study_name"] = HOSTILE_TEXT
        f.move("designs/design0", f"designs/d{HOSTILE_TEXT}")
    assert main(["show", str(path)]) == EXIT_OK
    out = capsys.readouterr().out
    for raw in ("\x1b", "\r", "\x07", "\x9b", "\u202e"):
        assert raw not in out
    assert "\\x1b[2J" in out and "\\x0d\\x0aFAKE LINE" in out and "\\u202e" in out
    assert all(not line.startswith("FAKE") for line in out.splitlines())
    assert main(["show", str(path), "--design", "nope"]) == EXIT_BAD_INPUT
    line = _one_error_line(capsys.readouterr().err, "show")
    assert "\x1b" not in line and "\\x1b" in line


def test_error_messages_escape_what_the_user_typed(capsys):
    assert main(["show", "no\x1b[31mfile.h5"]) == EXIT_BAD_INPUT
    line = _one_error_line(capsys.readouterr().err, "show")
    assert "\x1b" not in line and "\\x1b[31m" in line


# ---- bad verb arguments, exit codes, --quiet ----


@pytest.mark.parametrize(
    ("argv", "phrase"),
    [
        (["map", "{file}", "--design", "design0", "--res", "0"], "--res"),
        (["map", "{file}", "--design", "design0", "--res", "100000"], "--res"),
        (["map", "{file}", "--design", "design0", "--res", "ten"], "--res"),
        (["map", "{file}", "--design", "design0", "--axes", "s1,s2", "--res", "1000"],
         "[3, 200]"),
        (["map", "{file}", "--design", "design0", "--span", "-1"], "--span"),
        (["map", "{file}", "--design", "design0", "--span", "nan"], "--span"),
        (["map", "{file}", "--design", "design0", "--axes", "kpas"], "--axes"),
        (["simulate", "{file}", "--design", "design0", "--perturbation", "nan"],
         "--perturbation"),
        (["simulate", "{file}", "--design", "design0", "--perturbation", "2"], "--perturbation"),
        (["simulate", "{file}", "--design", "../x"], "--design"),
        (["run", str(TINY), "--workers", "0"], "--workers"),
        (["frobnicate"], "invalid choice"),
    ],
    ids=["res_0", "res_100000", "res_text", "region_res_1000", "span_negative", "span_nan",
         "one_axis", "perturbation_nan", "perturbation_2", "design_path", "workers_0",
         "unknown_verb"],
)  # fmt: skip
def test_bad_verb_arguments_exit_2_in_one_line(argv, phrase, results_file, capsys):
    argv = [a.format(file=results_file) for a in argv]
    assert main(argv) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1, err
    assert phrase in err and "error" in err


def _patch_summary(monkeypatch, fn):
    import codesign.app

    monkeypatch.setattr(codesign.app, "summary", fn)


def test_an_internal_fault_is_one_line_and_the_traceback_needs_debug(results_file, monkeypatch,
                                                                     capsys):  # fmt: skip
    def broken(path):
        return 1 / 0

    _patch_summary(monkeypatch, broken)
    assert main(["show", str(results_file)]) == EXIT_INTERNAL
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert "internal error (ZeroDivisionError: division by zero)" in err and "--debug" in err
    for argv in (["--debug", "show", str(results_file)], ["show", "--debug", str(results_file)]):
        assert main(argv) == EXIT_INTERNAL
        err = capsys.readouterr().err
        assert err.startswith("Traceback") and "ZeroDivisionError" in err


@pytest.mark.parametrize(
    ("exc", "code", "phrase"),
    [
        (MemoryError(), EXIT_BAD_INPUT, "out of memory"),
        (RunInterrupted("stopped by SIGTERM", 15), 143, "stopped by SIGTERM"),
        (RunInterrupted("stopped by SIGINT", 2), 130, "stopped by SIGINT"),
        (KeyboardInterrupt(), 130, "interrupted"),
        (PermissionError("no access"), EXIT_BAD_INPUT, "no access"),
        (SystemExit(0), EXIT_INTERNAL, "SystemExit"),
    ],
    ids=["memory", "sigterm", "sigint", "ctrl_c", "permission", "system_exit"],
)
def test_every_exception_maps_to_its_exit_code(exc, code, phrase, results_file, monkeypatch,
                                               capsys):  # fmt: skip
    def raises(path):
        raise exc

    _patch_summary(monkeypatch, raises)
    assert main(["show", str(results_file)]) == code
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and phrase in err


def test_quiet_silences_solver_output_but_casadi_warnings_stay_one_line(
    results_file, monkeypatch, capsys
):
    import casadi as ca

    def noisy(path):
        x = ca.SX.sym("x")
        options = {"ipopt.print_level": 5, "print_time": True, "warn_initial_bounds": True}
        ca.nlpsol("noisy", "ipopt", {"x": x, "f": (x - 1) ** 2}, options)(x0=5, lbx=0, ubx=1)
        return "summary"

    _patch_summary(monkeypatch, noisy)
    assert main(["show", str(results_file)]) == EXIT_OK
    out, err = capsys.readouterr()
    line = "codesign show: warning: CasADi: Nlpsol: The initial guess does not satisfy LBX"
    assert "Ipopt" in out and err.startswith(line) and len(err.splitlines()) == 1, err
    assert main(["show", "--quiet", str(results_file)]) == EXIT_OK
    out, err = capsys.readouterr()
    assert out == "" and err.startswith(line) and len(err.splitlines()) == 1, err
    monkeypatch.undo()
    assert main(["show", "--quiet", str(results_file) + ".absent"]) == EXIT_BAD_INPUT
    assert "error" in capsys.readouterr().err
