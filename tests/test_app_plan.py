"""codesign.app.plan: ``codesign plan`` stops on a signal before it touches its file.

The planning itself is exercised end to end by ``tests/test_studies.py``; here a
real SIGINT, recorded by the command line's handlers while the study loads,
must stop ``plan_study`` before it creates the results file.

Import convention::

    import codesign as cds
"""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import pytest

from codesign import study
from codesign._runtime import interrupt as _interrupt
from codesign._runtime.signals import StopOnSignals
from codesign.app import plan_study
from codesign.errors import RunInterrupted

STUDY = Path(__file__).resolve().parents[1] / "studies" / "plan_parallel_jaw.toml"


def test_a_plan_signalled_before_it_starts_writes_nothing(tmp_path):
    path = tmp_path / "plan.h5"
    with StopOnSignals("plan"):  # installed by codesign.cli.main before the study loads
        s = study.load(STUDY)
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.01)
        with pytest.raises(RunInterrupted, match="stopped on SIGINT; nothing was written") as exc:
            plan_study(s, output=path)
    _interrupt.clear()
    assert exc.value.signum == signal.SIGINT
    assert list(tmp_path.iterdir()) == []
