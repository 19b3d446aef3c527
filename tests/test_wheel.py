"""The wheel, installed into a fresh virtual environment, is what a colleague gets.

The wheel is built offline from a copy of the sources (``pip wheel
--no-build-isolation``: the test environment's setuptools, no index), installed
without dependencies into a new venv that borrows this environment's packages
(CasADi, numpy, …) through a ``.pth`` line, and run from an empty folder, so that
nothing of the source tree is importable: the shipped studies must come from
the wheel. Then a colleague's side of sharing a results file: a study whose
topology module is given by a temporary path, run, the path deleted, and the
figures drawn from the file alone — with ``--trust``, and refused without it.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
import venv
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SOURCES = ("codesign", "gripper_topologies", "studies", "pyproject.toml", "README.md", "LICENSE")

pytestmark = pytest.mark.slow


def _run(argv, cwd, env=None, check=True) -> subprocess.CompletedProcess:
    done = subprocess.run(argv, cwd=cwd, env=env, capture_output=True, text=True, check=False,
                          stdin=subprocess.DEVNULL, timeout=600)  # fmt: skip
    if check and done.returncode != 0:
        raise AssertionError(f"{argv} exited {done.returncode}:\n{done.stdout}\n{done.stderr}")
    return done


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    src = tmp_path_factory.mktemp("src")
    for name in SOURCES:
        path = ROOT / name
        if path.is_dir():
            shutil.copytree(path, src / name, ignore=shutil.ignore_patterns("__pycache__"))
        else:
            shutil.copy2(path, src / name)
    out = tmp_path_factory.mktemp("dist")
    _run([sys.executable, "-m", "pip", "wheel", str(src), "--no-deps", "--no-build-isolation",
          "--no-index", "-q", "-w", str(out)], cwd=src)  # fmt: skip
    (built,) = out.glob("codesign-*.whl")
    return built


@pytest.fixture(scope="module")
def colleague(tmp_path_factory, wheel):
    """A fresh venv with the wheel installed; returns (its bin folder, env, an empty folder)."""
    env_dir = tmp_path_factory.mktemp("venv")
    venv.EnvBuilder(with_pip=False).create(env_dir)
    python = env_dir / "bin" / "python"
    _run([sys.executable, "-m", "pip", "--python", str(python), "install", "--no-deps",
          "--no-index", "-q", str(wheel)], cwd=env_dir)  # fmt: skip
    site = Path(_run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()"
                      "['purelib'])"], cwd=env_dir).stdout.strip())  # fmt: skip
    # this environment's dependencies, after the venv's own site-packages (the wheel first);
    # a plain path line: the editable install's finder in that folder is not started
    (site / "_borrowed_dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["PATH"] = f"{env_dir / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    home = tmp_path_factory.mktemp("home")
    return env_dir / "bin", env, home


def test_the_wheel_holds_the_studies_licence_and_metadata(wheel):
    with zipfile.ZipFile(wheel) as z:
        names = set(z.namelist())
        meta = next(n for n in names if n.endswith(".dist-info/METADATA"))
        text = z.read(meta).decode()
    for study in (ROOT / "studies").glob("*.toml"):
        assert f"codesign/studies_data/{study.name}" in names, study.name
    assert any(n.endswith(".dist-info/licenses/LICENSE") for n in names)
    assert "License-Expression: BSD-3-Clause" in text
    assert "Author: the codesign developers" in text
    assert "Project-URL: Source," in text
    assert not any(n.startswith(("tests/", "benchmarks/", "studies/")) for n in names)


def test_the_installed_package_is_the_wheels_not_the_source_trees(colleague):
    bin_dir, env, home = colleague
    done = _run([str(bin_dir / "python"), "-c", "import codesign, codesign.studies_data as s; "
                 "print(codesign.__file__); print(s.__file__)"], cwd=home, env=env)  # fmt: skip
    for line in done.stdout.split():
        assert line.startswith(str(bin_dir.parent)) and str(ROOT) not in line, line


def test_a_colleague_lists_copies_and_runs_a_shipped_study(colleague):
    bin_dir, env, home = colleague
    codesign = str(bin_dir / "codesign")
    listing = _run([codesign, "studies"], cwd=home, env=env).stdout
    for study in (ROOT / "studies").glob("*.toml"):
        assert study.stem in listing
    _run([codesign, "init", "fixture_coin_snapping"], cwd=home, env=env)
    copy = home / "fixture_coin_snapping.toml"
    assert copy.read_bytes() == (ROOT / "studies" / "fixture_coin_snapping.toml").read_bytes()
    again = _run([codesign, "init", "fixture_coin_snapping"], cwd=home, env=env, check=False)
    assert again.returncode == 2 and "--force" in again.stderr
    _run([codesign, "run", copy.name, "--set", "search.samples=8", "--workers", "1", "-q"],
         cwd=home, env=env)  # fmt: skip
    shown = _run([codesign, "show", "results/fixture_coin_snapping.h5"], cwd=home, env=env)
    assert "status complete" in shown.stdout and "design0" in shown.stdout


def test_a_results_file_is_plotted_after_its_topology_modules_path_is_deleted(colleague):
    bin_dir, env, home = colleague
    codesign = str(bin_dir / "codesign")
    work = home / "sender"
    work.mkdir()
    _run([codesign, "init", "fixture", "--out", str(work / "my_fixture.py")], cwd=work, env=env)
    text = (ROOT / "tests" / "data" / "tiny_fixture.toml").read_text(encoding="utf-8")
    (work / "mine.toml").write_text(text.replace('topology = "fixture"',
                                                 'topology = "my_fixture.py"'))  # fmt: skip
    out = home / "shared.h5"
    _run([codesign, "run", "mine.toml", "--workers", "1", "--output", str(out), "-q"],
         cwd=work, env=env)  # fmt: skip
    shutil.rmtree(work)  # the receiving side has the results file only
    refused = _run([codesign, "plot", str(out), "--out", str(home / "no")], cwd=home, env=env,
                   check=False)  # fmt: skip
    assert refused.returncode == 2 and "pass --trust" in refused.stderr
    assert len(refused.stderr.strip().splitlines()) == 1 and not (home / "no").exists()
    _run([codesign, "plot", str(out), "--out", str(home / "figures"), "--trust", "-q"],
         cwd=home, env=env)  # fmt: skip
    assert any((home / "figures").glob("*.png"))
    simulated = _run([codesign, "simulate", str(out), "--design", "design0", "--trust"],
                     cwd=home, env=env)  # fmt: skip
    assert "design0: decays" in simulated.stdout
