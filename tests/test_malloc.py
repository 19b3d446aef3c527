"""Tests of codesign._runtime.malloc: a study's processes keep IPOPT-sized work arrays on the heap.

The claim is checked by what glibc itself reports, not by the code's own flags:
whether a 4 MiB array allocated a second time is an ``mmap``-ed block
(``mallinfo2().hblkhd`` grows by its size) or comes from the heap. Each check
runs in a fresh interpreter (or fresh workers) started with Dask's nanny setting
``MALLOC_TRIM_THRESHOLD_=65536``, under which glibc maps every such array anew
(the demo study's solves ran 25–40 % slower so).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from codesign._runtime import malloc as _malloc
from codesign._runtime import selftest as _selftest
from codesign.parallel import ProcessExecutor

pytestmark = pytest.mark.skipif(
    not sys.platform.startswith("linux"), reason="glibc's mallopt is used on Linux only"
)

DASK_NANNY = {"MALLOC_TRIM_THRESHOLD_": "65536"}

_PROBE = """
import json
from codesign._runtime import malloc as _malloc
from codesign._runtime import selftest as _selftest
before, _ = _selftest.mapped(None, 4)
tuned = _malloc.tune()
after, _ = _selftest.mapped(None, 4)
print(json.dumps([before, tuned, after, _malloc.tune()]))
"""


def _probe(**env) -> list:
    proc = subprocess.run([sys.executable, "-c", _PROBE], capture_output=True, text=True,
                          env=os.environ | DASK_NANNY | env, timeout=120)  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    return json.loads(proc.stdout)


def test_tuned_process_reuses_freed_work_arrays_under_dasks_trim_setting():
    before, tuned, after, again = _probe()
    assert before  # the setting does map the array (the test can fail)
    assert tuned and again  # set once, then reported as set
    assert not after


def test_codesign_tune_malloc_0_leaves_the_allocator_alone():
    before, tuned, after, _ = _probe(**{_malloc.ENVIRONMENT_SWITCH: "0"})
    assert not tuned
    assert before and after


def test_pool_workers_tune_their_allocator_before_the_first_unit(monkeypatch):
    for name, value in DASK_NANNY.items():
        monkeypatch.setenv(name, value)  # read by each spawned worker's C library at start
    with ProcessExecutor(2, start_method="spawn") as executor:
        rows = executor.map_units(_selftest.mapped, [4, 4, 4, 4])
    assert os.getpid() not in {pid for _, pid in rows}
    assert not any(was_mapped for was_mapped, _ in rows)
