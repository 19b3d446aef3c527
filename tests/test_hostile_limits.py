"""Hostile input, round three: no exit 3 for bad input, bounded reads, honest messages.

Each test is one reproduction of a hostile or careless use, and asserts its end:
exit 2 with one line naming file, key and value (or, for the resume case, a
successful resume). Numbers that overflow, nesting past :data:`MAX_NESTING`,
names the writer would refuse; ``--resume`` with ``--set``; a small results
file declaring gigabytes; strings of megabytes and raw control bytes; a
read-only file system, a full disk, two runs starting at once, a late SIGINT;
``map`` over a stored map; warnings as one line; ``show | head``.
"""

from __future__ import annotations

import errno
import os
import shutil
import signal
import subprocess
import sys
import warnings
from pathlib import Path

import h5py
import numpy as np
import pytest

from codesign.cli import EXIT_BAD_INPUT, EXIT_BROKEN_PIPE, EXIT_OK, main
from codesign.study import MAX_NESTING

ROOT = Path(__file__).resolve().parents[1]
STUDIES = ROOT / "studies"
TINY = ROOT / "tests" / "data" / "tiny_fixture.toml"


def _one_error_line(err: str, verb: str) -> str:
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"codesign {verb}: error: "), err
    assert "Traceback" not in err and "RuntimeWarning" not in err
    return lines[0]


@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> Path:
    """A complete results file of the tiny fixture study (about 5 s)."""
    path = tmp_path_factory.mktemp("tiny") / "tiny.h5"
    assert main(["run", str(TINY), "--workers", "1", "--quiet", "--output", str(path)]) == EXIT_OK
    return path


def _copy(src: Path, folder: Path, name: str = "copy.h5") -> Path:
    dst = folder / name
    shutil.copy(src, dst)
    return dst


# ---- studies: numbers, nesting, names ----


@pytest.mark.parametrize(
    ("study", "setting", "key"),
    [
        ("plan_parallel_jaw", "object.r=1e300", "object.r = 1e+300"),
        ("plan_parallel_jaw", "contact.G=1e300", "contact.G = 1e+300"),
        ("whole_arm_ellipse", "object.a=1e300", "object.a = 1e+300"),
        ("plan_parallel_jaw", "object.r=1e-300", "object.r = 1e-300"),
        ("plan_parallel_jaw", "object.r=" + "9" * 400, "object.r = 999"),
    ],
)
@pytest.mark.parametrize("verb", ["check", "run"])
def test_numbers_that_overflow_are_one_line_naming_file_key_and_value(
    study, setting, key, verb, tmp_path, capsys
):
    path = STUDIES / f"{study}.toml"
    argv = [verb, str(path), "--set", setting]
    if verb == "run":
        argv += ["--output", str(tmp_path / "x.h5")]
    assert main(argv) == EXIT_BAD_INPUT
    line = _one_error_line(capsys.readouterr().err, verb)
    assert str(path) in line and key in line, line
    assert not (tmp_path / "x.h5").exists()


def test_a_multi_file_check_reports_every_file(capsys):
    files = [STUDIES / "plan_parallel_jaw.toml", STUDIES / "whole_arm_ellipse.toml"]
    assert main(["check", *map(str, files), "--set", "contact.G=1e300"]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 2 and all("contact.G = 1e+300" in e for e in err), err
    assert [str(f) in e for f, e in zip(files, err, strict=True)] == [True, True]


@pytest.mark.parametrize("depth", [MAX_NESTING + 1, 100_000])
def test_nesting_past_the_stated_depth_is_one_line(depth, tmp_path, capsys):
    path = tmp_path / "deep.toml"
    path.write_text(f'name = "deep"\nv = {"[" * depth}{"]" * depth}\n', encoding="utf-8")
    assert main(["check", str(path)]) == EXIT_BAD_INPUT
    line = _one_error_line(capsys.readouterr().err, "check")
    assert str(path) in line and f"deeper than {MAX_NESTING} levels" in line


def _study_with(tmp_path: Path, old: str, new: str) -> Path:
    text = (STUDIES / "plan_parallel_jaw.toml").read_text(encoding="utf-8")
    assert old in text
    path = tmp_path / "study.toml"
    path.write_text(text.replace(old, new, 1), encoding="utf-8")
    return path


@pytest.mark.parametrize(
    ("old", "new", "key"),
    [
        ('name = "apple"', 'name = "../../apple/x"', "object.name"),
        ('name = "apple"', 'name = ".."', "object.name"),
        ('name = "plan_parallel_jaw"', 'name = "a\\u001b[31mb\\nc"', "name"),
        ('name = "plan_parallel_jaw"', 'name = "' + "n" * 300 + '"', "name"),
        ('name = "apple"', 'name = "ap\\u202eple"', "object.name"),
    ],
    ids=["dot_dot_slash", "dot_dot", "esc_and_newline", "300_characters", "bidi_override"],
)
def test_check_refuses_the_names_run_would_refuse(old, new, key, tmp_path, capsys):
    path = _study_with(tmp_path, old, new)
    assert main(["check", str(path)]) == EXIT_BAD_INPUT
    line = _one_error_line(capsys.readouterr().err, "check")
    assert f"{path}: {key} = " in line, line
    assert "\x1b" not in line and "\u202e" not in line


def test_a_string_past_the_limit_is_one_line(tmp_path, capsys):
    path = _study_with(tmp_path, "description = ", 'description = "' + "d" * 20_000 + '"\nx = ')
    assert main(["check", str(path)]) == EXIT_BAD_INPUT
    line = _one_error_line(capsys.readouterr().err, "check")
    assert "description" in line and "10000 characters" in line and len(line) < 400


# ---- resume with --set ----


def test_resume_with_set_of_an_unchanged_value_resumes(tiny, tmp_path, capsys):
    path = _copy(tiny, tmp_path)
    argv = ["run", str(TINY), "--resume", "--set", "search.samples=8", "--output", str(path)]
    assert main([*argv, "--workers", "1"]) == EXIT_OK
    assert "already complete" in capsys.readouterr().out


def test_resume_lists_only_the_keys_that_differ(tmp_path, capsys):
    path = tmp_path / "six.h5"
    argv = ["run", str(TINY), "--workers", "1", "--quiet", "--output", str(path)]
    assert main([*argv, "--set", "search.samples=6"]) == EXIT_OK
    assert main([*argv, "--resume"]) == EXIT_BAD_INPUT
    line = _one_error_line(capsys.readouterr().err, "run")
    assert "the study changed since this file was written (search.samples);" in line, line
    assert main([*argv, "--resume", "--set", "search.samples=6"]) == EXIT_OK


# ---- results files: bounded reads ----

READ_VERBS = [
    ["show"],
    ["show", "--design", "design0"],
    ["simulate", "--design", "design0"],
    ["map", "--design", "design0", "--axes", "s1,s2"],
    ["plot", "--out", "{tmp}/figures"],
    ["report", "--out", "{tmp}/report.html"],
    ["export", "--csv", "{tmp}/csv"],
]


def _trace_of_10_gb(f: h5py.File) -> None:
    sim = f["designs/design0/simulation"]
    del sim["dn"]
    sim.create_dataset("dn", shape=(671_088_640, 2), chunks=(65536, 2), dtype="f8")


def _margin_with_an_extra_axis(f: h5py.File) -> None:
    g = f["feasibility/ellipse"]
    shape = g["margin"].shape
    del g["margin"]
    g.create_dataset("margin", shape=(*shape, 10**8), chunks=(1, 1, 65536), dtype="f8")


def _many_datasets_of_40_mib(f: h5py.File) -> None:
    for i in range(8):  # each under the per-dataset cap, 320 MiB together
        f["designs/design0"].create_dataset(f"pad{i}", shape=(5_242_880,), chunks=(65536,),
                                            dtype="f8")  # fmt: skip


def _trace_longer_than_its_time_axis(f: h5py.File) -> None:
    sim = f["designs/design0/simulation"]
    dn = sim["dn"][()]
    del sim["dn"]
    sim["dn"] = np.concatenate([dn, dn])


@pytest.mark.parametrize("verb", READ_VERBS, ids=lambda v: "_".join(v).replace("-", ""))
@pytest.mark.parametrize(
    ("edit", "phrase"),
    [
        (_trace_of_10_gb, "a reader reads at most 64 MiB a dataset"),
        (_margin_with_an_extra_axis, "a reader reads at most 64 MiB a dataset"),
        (_many_datasets_of_40_mib, "a reader reads at most 64 MiB + 32 x the file's size"),
        (_trace_longer_than_its_time_axis, "expected"),
    ],
    ids=["trace_10_GB", "margin_extra_axis", "many_40_MiB", "trace_longer_than_t"],
)
def test_a_small_file_declaring_more_than_its_layout_allows_is_refused(
    edit, phrase, verb, tiny, tmp_path, capsys
):
    path = _copy(tiny, tmp_path)
    with h5py.File(path, "r+") as f:
        edit(f)
    assert path.stat().st_size < 4_000_000
    argv = [verb[0], str(path), *(a.format(tmp=tmp_path) for a in verb[1:])]
    assert main(argv) == EXIT_BAD_INPUT
    line = _one_error_line(capsys.readouterr().err, verb[0])
    assert phrase in line and str(path) in line, line


@pytest.mark.slow
def test_show_and_report_cut_long_strings_and_escape_control_bytes(tiny, tmp_path, capsys):
    path = _copy(tiny, tmp_path)
    with h5py.File(path, "r+") as f:
        f.attrs["study_name"] = "evil\x1b[31m\x07" + "N" * 20_000_000
        f["designs/design0"].attrs["message"] = "msg\x1b]0;title\x07"
        f.attrs["study_toml"] = f.attrs["study_toml"].replace("# A tiny", "# A \x1b[5mtiny")
    assert main(["show", str(path)]) == EXIT_OK
    out = capsys.readouterr().out
    assert len(out) < 5000 and "more characters]" in out
    assert "\x1b" not in out and "\x07" not in out and "\\x1b[31m" in out
    page = tmp_path / "report.html"
    assert main(["report", str(path), "--out", str(page)]) == EXIT_OK
    html = page.read_bytes()
    assert len(html) < 2_000_000, len(html)
    assert b"\x1b" not in html and b"\x07" not in html and b"\\x1b[5mtiny" in html


# ---- messages that say what happened ----


def test_a_read_only_file_system_is_named_as_such(tiny, tmp_path, monkeypatch):
    from codesign.errors import ResultsError
    from codesign.results import _append

    path = _copy(tiny, tmp_path)

    class ReadOnly:
        f_flag = os.ST_RDONLY

    import xarray as xr

    bundle = xr.Dataset({"margin": ("a", np.zeros(3), {"units": "1"})},
                        coords={"a": ("a", np.arange(3.0), {"units": "1"})},
                        attrs={"axes": ["a"]})  # fmt: skip
    before = path.read_bytes()
    monkeypatch.setattr(_append.os, "access", lambda *a, **k: False)
    monkeypatch.setattr(_append.os, "statvfs", lambda p: ReadOnly())
    with pytest.raises(ResultsError, match="read-only file system"):
        _append._append(path, "maps", "x", bundle, False, "append_map")
    monkeypatch.setattr(_append.os, "statvfs", lambda p: type("RW", (), {"f_flag": 0})())
    with pytest.raises(ResultsError, match="permission denied"):
        _append._append(path, "maps", "x", bundle, False, "append_map")
    assert path.read_bytes() == before


def test_a_full_disk_names_the_file(tmp_path, monkeypatch):
    from codesign.results import _storage

    def full(fd, data):
        raise OSError(errno.ENOSPC, "No space left on device")

    f = _storage.memory_file()
    f.attrs["x"] = 1
    monkeypatch.setattr(_storage.os, "write", full)
    target = tmp_path / "full.h5"
    with pytest.raises(OSError, match="No space left on device") as info:
        _storage.commit_image(f, target)
    assert str(target) in str(info.value) and info.value.errno == errno.ENOSPC
    assert not target.exists()


def test_two_runs_starting_at_once_tell_the_loser_in_the_cli_s_words(tmp_path, monkeypatch,
                                                                     capsys):  # fmt: skip
    from codesign import results

    original = results.ResultsWriter.__init__
    path = tmp_path / "race.h5"

    def the_other_run_was_faster(self, target, *args, **kwargs):
        Path(target).write_bytes(b"another run's file")
        return original(self, target, *args, **kwargs)

    monkeypatch.setattr(results.ResultsWriter, "__init__", the_other_run_was_faster)
    argv = ["run", str(TINY), "--workers", "1", "--quiet", "--output", str(path)]
    assert main(argv) == EXIT_BAD_INPUT
    line = _one_error_line(capsys.readouterr().err, "run")
    assert "another run created this results file" in line and str(path) in line
    assert "overwrite=True" not in line and "ResultsWriter" not in line
    assert path.read_bytes() == b"another run's file"


def test_a_signal_after_the_last_check_exits_128_plus_it_with_one_line(monkeypatch, capfd):
    from codesign._runtime import signals as _signals

    ends = []
    monkeypatch.setattr(_signals.os, "_exit", ends.append)
    monkeypatch.setattr(_signals, "_ending", {"code": 0, "late": signal.SIGINT})
    _signals._last()
    assert ends == [130]
    err = capfd.readouterr().err
    assert err == ("codesign: SIGINT came as the command ended; its work is done and what it "
                   "wrote is complete\n")  # fmt: skip
    monkeypatch.setattr(_signals, "_ending", {"code": 0})
    _signals._last()
    assert ends == [130, 0] and capfd.readouterr().err == ""


def test_every_warning_is_one_line_on_the_cli_channel(tiny, monkeypatch, capsys):
    import codesign.app
    from codesign.objects import ExcludedSamplesWarning

    def noisy(path):
        warnings.warn("3 of 64 boundary samples excluded", ExcludedSamplesWarning, stacklevel=1)
        with np.errstate(over="warn"):
            np.float64(1e308) * np.float64(10.0)
        print("CasADi - 2026-01-01 00:00:00 WARNING(\"NLP is overconstrained: There are 7 "
              "equality constraints but only 6 variables.\") [.../nlpsol.cpp:757]",
              file=sys.stderr)  # fmt: skip
        return "summary"

    monkeypatch.setattr(codesign.app, "summary", noisy)
    assert main(["show", str(tiny)]) == EXIT_OK
    out, err = capsys.readouterr()
    assert out == "summary\n"
    assert err.splitlines() == [
        "codesign show: warning: 3 of 64 boundary samples excluded",
        "codesign show: warning: RuntimeWarning: overflow encountered in scalar multiply",
        "codesign show: warning: CasADi: NLP is overconstrained: There are 7 equality "
        "constraints but only 6 variables.",
    ]


def test_show_into_a_closed_pipe_exits_quietly(tiny):
    proc = subprocess.Popen([sys.executable, "-m", "codesign", "show", str(tiny)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)  # fmt: skip
    proc.stdout.close()  # `| head` that has read enough
    assert proc.wait(timeout=120) == EXIT_BROKEN_PIPE
    assert proc.stderr.read() == b""


# ---- map over a stored map; show lists region maps ----


@pytest.mark.slow
def test_map_keeps_a_stored_map_unless_replace_and_names_what_it_replaced(tiny, tmp_path,
                                                                          capsys):  # fmt: skip
    path = _copy(tiny, tmp_path)
    argv = ["map", str(path), "--design", "design0", "--axes", "s1,s2"]
    assert main(argv) == EXIT_OK
    assert "stored /regions/design0_regions" in capsys.readouterr().out
    before = path.read_bytes()
    assert main(argv) == EXIT_BAD_INPUT
    line = _one_error_line(capsys.readouterr().err, "map")
    assert "already has /regions/design0_regions (8 x 8); it is kept" in line, line
    assert "--replace" in line and path.read_bytes() == before
    assert main([*argv, "--res", "4", "--replace"]) == EXIT_OK
    out, err = capsys.readouterr()
    assert "stored /regions/design0_regions" in out
    assert [e for e in err.splitlines() if "replaced" in e] == [
        f"codesign map: warning: {path}: replaced /regions/design0_regions (8 x 8) by a 4 x 4 map"
    ]
    assert main(["show", str(path)]) == EXIT_OK
    assert "  region maps: design0_regions" in capsys.readouterr().out.splitlines()


# ---- units ----


def test_pint_xarray_quantifies_every_group_of_a_run(tiny):
    import pint_xarray  # noqa: F401  (registers the .pint accessor)
    import xarray as xr

    groups = ["/"]
    with h5py.File(tiny, "r") as f:
        f.visititems(lambda n, o: groups.append(f"/{n}") if isinstance(o, h5py.Group) else None)
    for group in groups:
        with xr.open_dataset(tiny, group=group, engine="h5netcdf") as ds:
            ds.pint.quantify()  # TypeError: unhashable type: 'list' in layout 1.2
    with xr.open_dataset(tiny, group="/designs/design0", engine="h5netcdf") as ds:
        q = ds.pint.quantify()
        assert str(q["decay_rate"].pint.units) == "1 / second"
        assert "units" not in ds["q"].attrs and len(ds["q"].attrs["entry_units"]) == ds["q"].size


def test_a_dimension_table_naming_itself_is_an_unknown_key(tmp_path, capsys):
    # found by python -m benchmarks fuzz: DimensionSpec() got multiple values for 'name'
    text = TINY.read_text(encoding="utf-8").replace("cells = 2", 'cells = 2\nname = "other"', 1)
    path = tmp_path / "study.toml"
    path.write_text(text, encoding="utf-8")
    assert main(["check", str(path)]) == EXIT_BAD_INPUT
    line = _one_error_line(capsys.readouterr().err, "check")
    assert 'gripper.dimensions.pad1_x.name = "other": unknown key' in line, line


@pytest.mark.slow
def test_plot_of_a_file_still_being_written_warns_in_one_line(tiny, tmp_path, capsys):
    path = _copy(tiny, tmp_path)
    with h5py.File(path, "r+") as f:
        f.attrs["status"] = "running"
    assert main(["plot", str(path), "--out", str(tmp_path / "figures")]) == EXIT_OK
    err = capsys.readouterr().err
    assert err == (f"codesign plot: warning: {path}: status is 'running', not 'complete' — the "
                   "run was interrupted or failed; its results are partial\n"), err  # fmt: skip


def test_show_of_an_object_without_its_feasibility_table_says_so(tiny, tmp_path, capsys):
    # found by python -m benchmarks fuzz: KeyError 'ellipse', exit 3
    path = _copy(tiny, tmp_path)
    with h5py.File(path, "r+") as f:
        del f["feasibility/ellipse"]
    assert main(["show", str(path)]) == EXIT_OK
    assert "  object 'ellipse': no feasibility table" in capsys.readouterr().out.splitlines()
