"""``codesign studies`` and ``codesign init``: the shipped studies and topologies."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

import gripper_topologies
from codesign.app import studies
from codesign.cli import EXIT_BAD_INPUT, EXIT_OK, main
from codesign.errors import ArgumentError

ROOT = Path(__file__).resolve().parents[1]
STUDY_FILES = sorted((ROOT / "studies").glob("*.toml"))


def test_the_shipped_studies_are_the_repositorys_study_files_with_their_descriptions():
    listed = {s.name: s for s in studies.shipped() if s.kind == "study"}
    assert sorted(listed) == [p.stem for p in STUDY_FILES] and listed
    for path in STUDY_FILES:
        item = listed[path.stem]
        assert item.text() == path.read_text(encoding="utf-8")  # one copy: the same file
        assert item.description == " ".join(tomllib.loads(item.text())["description"].split())


def test_the_shipped_topologies_are_every_public_topology_module():
    listed = [s.name for s in studies.shipped() if s.kind == "topology"]
    assert tuple(listed) == gripper_topologies.available()
    for item in studies.shipped():
        assert item.description and item.description != "(no description)", item.name
        assert "\n" not in item.description


def test_codesign_studies_prints_one_line_per_study_and_topology(capsys):
    assert main(["studies"]) == EXIT_OK
    out = capsys.readouterr().out
    for item in studies.shipped():
        lines = [line for line in out.splitlines() if line.split()[:1] == [item.name]]
        assert len(lines) == 1, item.name
        assert item.description in lines[0]
    assert "codesign init NAME" in out


def test_init_copies_a_study_that_checks_and_refuses_to_overwrite_it(tmp_path, monkeypatch,
                                                                      capsys):  # fmt: skip
    monkeypatch.chdir(tmp_path)
    assert main(["init", "fixture_coin_snapping"]) == EXIT_OK
    copy = tmp_path / "fixture_coin_snapping.toml"
    shipped = ROOT / "studies" / "fixture_coin_snapping.toml"
    assert copy.read_bytes() == shipped.read_bytes()
    assert main(["check", str(copy)]) == EXIT_OK
    copy.write_text("# mine\n", encoding="utf-8")
    capsys.readouterr()
    assert main(["init", "fixture_coin_snapping"]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "exists" in err and "--force" in err
    assert copy.read_text(encoding="utf-8") == "# mine\n"  # untouched
    assert main(["init", "fixture_coin_snapping.toml", "--force"]) == EXIT_OK
    assert copy.read_bytes() == shipped.read_bytes()


def test_init_writes_into_a_folder_or_to_a_file_given_by_out(tmp_path):
    folder = tmp_path / "here"
    folder.mkdir()
    assert studies.init("whole_arm_ellipse", folder) == folder / "whole_arm_ellipse.toml"
    assert studies.init("whole_arm_ellipse", tmp_path / "mine.toml") == tmp_path / "mine.toml"
    assert (tmp_path / "mine.toml").read_text(encoding="utf-8") == (
        ROOT / "studies" / "whole_arm_ellipse.toml"
    ).read_text(encoding="utf-8")
    with pytest.raises(ArgumentError, match="not an existing folder"):
        studies.init("whole_arm_ellipse", f"{tmp_path / 'missing'}/")


def test_init_of_an_unknown_name_lists_the_known_ones(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["init", "whole_arm_elipse"]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "'whole_arm_elipse'" in err
    for item in studies.shipped():
        assert item.name in err
    assert list(tmp_path.iterdir()) == []


def test_a_copied_topology_module_builds_the_shipped_topology_from_its_path(tmp_path):
    path = studies.init("whole_arm_2r", tmp_path)
    assert path == tmp_path / "whole_arm_2r.py"
    mine, shipped = gripper_topologies.load(path), gripper_topologies.load("whole_arm_2r")
    assert mine.name == shipped.name
    assert mine.dimension_names == shipped.dimension_names
    assert [d.nominal for d in mine.dimensions] == [d.nominal for d in shipped.dimensions]
