"""A results file is self-contained: a topology module given by path is stored with it.

The tiny fixture study runs with its topology given as a copy of the shipped
``fixture`` module in a temporary folder; the folder is then deleted, as on a
colleague's machine, and the read verbs rebuild the designs from the stored
source — only with ``--trust``.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import h5py
import numpy as np
import pytest

import gripper_topologies
from codesign import results
from codesign.app import stored
from codesign.cli import EXIT_BAD_INPUT, EXIT_OK, main
from codesign.errors import ResultsError

TINY = Path(__file__).parent / "data" / "tiny_fixture.toml"
FIXTURE = Path(gripper_topologies.__file__).parent / "fixture.py"
MARK = "# a user's copy of the fixture topology\n"

pytestmark = pytest.mark.slow  # each module runs or plans a small study (seconds)


def _study_with_module(folder: Path) -> Path:
    """The tiny study with ``gripper.topology`` a module of its own folder (a relative path)."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "my_fixture.py").write_text(MARK + FIXTURE.read_text(encoding="utf-8"))
    text = TINY.read_text(encoding="utf-8").replace('topology = "fixture"',
                                                    'topology = "my_fixture.py"')  # fmt: skip
    assert 'topology = "my_fixture.py"' in text
    path = folder / "tiny_module.toml"
    path.write_text(text, encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def moved_run(tmp_path_factory):
    """A complete run whose topology module's folder no longer exists."""
    base = tmp_path_factory.mktemp("colleague")
    study = _study_with_module(base / "mine")
    out = base / "tiny_module.h5"
    assert main(["run", str(study), "--workers", "1", "--output", str(out), "-q"]) == EXIT_OK
    source = (base / "mine" / "my_fixture.py").read_text(encoding="utf-8")
    shutil.rmtree(base / "mine")
    return out, source


def test_a_run_stores_the_topology_modules_path_and_source(moved_run, capsys):
    out, source = moved_run
    assert main(["show", str(out)]) == EXIT_OK  # show rebuilds nothing: no trust needed
    assert "my_fixture.py': its source is stored in the file" in capsys.readouterr().out
    with results.open(out) as res:
        assert res.topology_source == source and res.topology_source.startswith(MARK)
        assert res.topology_path.endswith("my_fixture.py") and Path(res.topology_path).is_absolute()
        assert res.format_version == results.FORMAT_VERSION == "1.3"


def test_a_study_naming_its_topology_stores_no_source(tmp_path):
    out = tmp_path / "tiny.h5"
    assert main(["run", str(TINY), "--workers", "1", "--output", str(out), "-q"]) == EXIT_OK
    with results.open(out) as res:
        assert res.topology_source is None and res.topology_path is None
    with h5py.File(out) as f:
        assert "topology_source" not in f.attrs


@pytest.mark.parametrize("verb", ["plot", "report", "simulate", "export"])
def test_read_verbs_refuse_the_stored_module_without_trust_in_one_line(moved_run, tmp_path,
                                                                       capsys, verb):  # fmt: skip
    out, _ = moved_run
    extra = {"simulate": ["--design", "design0"],
             "export": ["--linear", str(tmp_path / "x" / "d.npz"), "--design", "design0"]}.get(
        verb, ["--out", str(tmp_path / "x")])  # fmt: skip
    assert main([verb, str(out), *extra]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "pass --trust" in err and "my_fixture.py" in err and "stores its source" in err
    assert not (tmp_path / "x").exists()


def test_plot_and_simulate_use_the_stored_module_with_trust_where_its_path_is_gone(
    moved_run, tmp_path, capsys
):
    out, _ = moved_run
    figures = tmp_path / "figures"
    assert main(["plot", str(out), "--out", str(figures), "--trust", "-q"]) == EXIT_OK
    assert any(figures.glob("*.png"))
    capsys.readouterr()
    assert main(["simulate", str(out), "--design", "design0", "--trust"]) == EXIT_OK
    text = capsys.readouterr().out
    assert "design0: decays" in text


def test_the_stored_module_rebuilds_the_stored_linearisation(moved_run):
    out, _ = moved_run
    with pytest.raises(ResultsError, match="pass --trust"):
        stored.design_point(out, "design0")
    model, point, _shape = stored.design_point(out, "design0", trust=True)  # checks D, Kp, Kd
    with results.open(out) as res:
        d = res.designs["design0"]
        lin = model.linearize(point)
        np.testing.assert_allclose(np.linalg.eigvals(lin.A).real.max(), -d.decay_rate,
                                   rtol=1e-9)  # fmt: skip


def test_an_existing_module_path_is_used_rather_than_the_stored_copy(tmp_path):
    study = _study_with_module(tmp_path / "mine")
    out = tmp_path / "tiny_module.h5"
    assert main(["run", str(study), "--workers", "1", "--output", str(out), "-q"]) == EXIT_OK
    broken = "raise RuntimeError('the module on disk ran')\n"
    (tmp_path / "mine" / "my_fixture.py").write_text(broken, encoding="utf-8")
    with results.open(out) as res:
        with pytest.raises(Exception, match="the module on disk ran"):
            stored.load_study(res, tmp_path / "mine", trust=True)


def test_resume_refuses_a_changed_topology_module_and_names_it(tmp_path, capsys):
    study = _study_with_module(tmp_path / "mine")
    out = tmp_path / "tiny_module.h5"
    assert main(["run", str(study), "--workers", "1", "--output", str(out), "-q"]) == EXIT_OK
    module = tmp_path / "mine" / "my_fixture.py"
    module.write_text(module.read_text(encoding="utf-8") + "\n# edited\n", encoding="utf-8")
    capsys.readouterr()
    assert main(["run", str(study), "--resume", "--output", str(out), "-q"]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert "the source of the topology module" in err and "my_fixture.py" in err
