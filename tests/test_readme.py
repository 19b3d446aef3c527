"""The README's Hello world runs as printed and reports named values with units."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"


def _hello_world() -> str:
    match = re.search(r"## Hello world\n.*?```python\n(.*?)```", README.read_text(), re.S)
    assert match, "the README has no Hello world block"
    return match.group(1)


@pytest.mark.slow
def test_hello_world_runs_and_prints_every_value_with_its_name_and_unit(tmp_path):
    out = subprocess.run([sys.executable, "-c", _hello_world()], cwd=tmp_path, text=True,
                         capture_output=True, check=True, timeout=600).stdout  # fmt: skip
    assert "verified True" in out
    for name in ("link1_length", "kps", "kpas", "kds", "kdas"):
        assert re.search(rf"{name} = -?[\d.e+-]+ \S+", out), name
    assert "N*m/rad" in out and "1/s" in out
    found = re.search(r"criterion margin (-?[\d.]+), decay rate (-?[\d.]+) 1/s", out)
    assert float(found.group(1)) > 0 and float(found.group(2)) > 0  # certified, exactly stable


def test_readme_headline_figures_are_the_copies_make_demo_published():
    """Each figure the README shows is in results/figures with the digest the demo recorded."""
    import hashlib

    from codesign.app.figures import HEADLINE

    root = README.parent
    shown = re.findall(r"\]\((results/figures/[^)]+\.png)\)", README.read_text())
    assert sorted(Path(s).name for s in shown) == sorted(HEADLINE)
    manifest = (root / "results" / "figures" / "MANIFEST.txt").read_text().splitlines()
    recorded = {line.split()[1]: line.split()[0] for line in manifest if not line.startswith("#")}
    assert "make demo" in manifest[0]
    for rel in shown:
        data = (root / rel).read_bytes()
        assert hashlib.sha256(data).hexdigest() == recorded[Path(rel).name], rel


def test_publish_headline_copies_the_figures_and_refuses_a_run_without_them(tmp_path):
    import hashlib

    from codesign.app.figures import publish_headline
    from codesign.errors import ResultsError

    src = tmp_path / "run_figures"
    src.mkdir()
    (src / "a.png").write_bytes(b"first figure")
    manifest = publish_headline(src, tmp_path / "out", names=("a.png",))
    digest = hashlib.sha256(b"first figure").hexdigest()
    assert f"{digest}  a.png  <- run_figures/a.png" in manifest.read_text()
    assert (tmp_path / "out" / "a.png").read_bytes() == b"first figure"
    with pytest.raises(ResultsError, match="lacks the figures"):
        publish_headline(src, tmp_path / "out", names=("b.png",))
