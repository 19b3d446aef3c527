"""codesign._runtime.signals: SIGINT and SIGTERM become a stop request, checked at safe points.

Real signals are sent to this process (the first one) and to a small child (the
second one, which ends the process at once). The command line's use of the
handlers — from ``main``'s start, signals during start-up and mid-run — is
tested on real ``codesign run`` processes in ``tests/test_crash.py``.

Import convention::

    import codesign as cds
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from codesign._runtime import interrupt as _interrupt
from codesign._runtime.signals import StopOnSignals, active, stopping
from codesign.errors import RunInterrupted

ROOT = Path(__file__).resolve().parents[1]


def _signal_self(signum: int) -> None:
    os.kill(os.getpid(), signum)
    time.sleep(0.01)  # Python runs the handler at the next bytecode boundary


def test_the_first_signal_only_records_a_stop_that_check_raises_with_its_number():
    previous = signal.getsignal(signal.SIGTERM)
    with StopOnSignals("run", "x.h5 is resumable with --resume") as stop:
        assert active() is stop
        stop.check()  # nothing requested yet
        _signal_self(signal.SIGTERM)  # the default would end this process
        assert _interrupt.requested() and _interrupt.signal_number() == signal.SIGTERM
        with pytest.raises(RunInterrupted, match=r"stopped on SIGTERM; x\.h5 is resumable") as exc:
            stop.check()
        assert exc.value.signum == signal.SIGTERM == stop.signum
    assert signal.getsignal(signal.SIGTERM) is previous and active() is None
    _interrupt.clear()


def test_a_nested_stopping_keeps_a_request_made_before_it_and_a_new_handler_clears_it():
    before = signal.getsignal(signal.SIGINT)  # (a test runner's worker may ignore SIGINT)
    with StopOnSignals("codesign") as outer:
        _signal_self(signal.SIGINT)  # e.g. while the study was loading
        with stopping("run", "nothing was written") as inner:
            assert inner is outer
            with pytest.raises(RunInterrupted, match="SIGINT; nothing was written"):
                inner.check()
        assert (outer.verb, outer.hint) == ("codesign", "")
    with stopping("run") as fresh:  # from Python: its own handlers, a clean start
        assert fresh is not outer and not _interrupt.requested()
        fresh.check()
    assert signal.getsignal(signal.SIGINT) is before  # restored


def test_a_second_signal_ends_the_process_at_once_with_one_line():
    child = (
        "import os, signal, time\n"
        "from codesign._runtime.signals import StopOnSignals\n"
        "with StopOnSignals('run', 'x.h5 is resumable with --resume'):\n"
        "    os.kill(os.getpid(), signal.SIGINT)\n"
        "    time.sleep(0.05)\n"
        "    os.kill(os.getpid(), signal.SIGINT)\n"
        "    time.sleep(30)\n"
        "print('not reached')\n"
    )
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run([sys.executable, "-c", child], env=env, capture_output=True,
                          text=True, timeout=60)  # fmt: skip
    assert proc.returncode == 128 + signal.SIGINT
    assert proc.stdout == ""
    assert proc.stderr.splitlines() == [
        "codesign run: SIGINT again, stopping at once; x.h5 is resumable with --resume"
    ]
