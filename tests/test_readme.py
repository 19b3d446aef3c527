"""The README's Hello world runs as printed and reports named values with units."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"


def _hello_world() -> str:
    match = re.search(r"## Hello world\n\n```python\n(.*?)```", README.read_text(), re.S)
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
    share = float(re.search(r"certified share of the \(kpas, kdas\) map: (\d+)%", out).group(1))
    assert share >= 25
