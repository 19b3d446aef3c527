"""Gripper topologies: one small module per topology, each a ``build(**options)`` factory.

A topology module describes joints, links and contact pads with design
dimensions (nominal values and bounds) and returns a frozen
:class:`codesign.kinematics.Topology`; it holds no solver code. Users may write
their own module (any ``.py`` file defining ``build``) and pass its path
wherever a topology name is accepted.

A user's module is Python code: loading it runs it with the caller's rights.
:func:`probe` runs it in a separate interpreter first, so that a module that
raises, calls ``sys.exit``, crashes the interpreter or never returns is reported
as one :class:`~codesign.errors.TopologyError` instead of taking the caller
down; :func:`load` itself turns ``SystemExit`` and any exception of the
module's code into a :class:`~codesign.errors.TopologyError`.

Import convention::

    import codesign as cds
    import gripper_topologies

    topology = gripper_topologies.load("whole_arm_2r")
"""

from __future__ import annotations

import functools
import importlib
import importlib.util
import inspect
import json
import os
import pkgutil
import signal
import subprocess
import sys
from pathlib import Path
from types import ModuleType

from codesign.errors import TopologyError
from codesign.kinematics import Topology

__all__ = ["PROBE_TIMEOUT", "available", "is_path", "load", "probe"]

PROBE_TIMEOUT = 120.0
"""Seconds :func:`probe` waits for a user's module to import and build [s]."""


def available() -> tuple[str, ...]:
    """Names of the topologies shipped in this package, sorted.

    Returns
    -------
    tuple of str
        Module names (without private ``_x`` helpers) usable with :func:`load`.
    """
    return tuple(
        sorted(m.name for m in pkgutil.iter_modules(__path__) if not m.name.startswith("_"))
    )


def is_path(name_or_path: str | os.PathLike[str]) -> bool:
    """True if ``name_or_path`` names a file (a user's module), not a topology of this package.

    A path-like object, a string ending in ``.py`` or containing a path separator.
    Only such names run code from outside this package when loaded.
    """
    if isinstance(name_or_path, os.PathLike):
        return True
    return name_or_path.endswith(".py") or "/" in name_or_path or os.sep in name_or_path


def _import_file(path: Path) -> ModuleType:
    """Import a user's topology file under a private module name."""
    if not path.is_file():
        raise TopologyError(f"topology file {str(path)!r} does not exist")
    mod_name = f"_codesign_user_topology_{abs(hash(str(path.resolve())))}"
    spec = importlib.util.spec_from_file_location(mod_name, path)
    if spec is None or spec.loader is None:
        raise TopologyError(f"topology file {str(path)!r} cannot be imported as Python")
    module = importlib.util.module_from_spec(spec)
    sys.modules[mod_name] = module  # dataclasses and pickling look modules up here
    try:
        spec.loader.exec_module(module)
    except (Exception, SystemExit) as exc:  # user code: a SystemExit must not end the caller
        sys.modules.pop(mod_name, None)
        raise TopologyError(
            f"topology file {str(path)!r} failed to import: {_described(exc)}"
        ) from exc
    return module


def _described(exc: BaseException) -> str:
    """``Type: message`` of an exception raised by a user's module, on one line."""
    if isinstance(exc, SystemExit):
        return f"it called sys.exit({exc.code!r})"
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def load(name_or_path: str | os.PathLike[str], **options: object) -> Topology:
    """Build a topology from a name in this package or a path to a user's file.

    Parameters
    ----------
    name_or_path : str or path-like
        A name from :func:`available` (e.g. ``"whole_arm_2r"``), or a path to a
        ``.py`` file that defines ``build(**options) -> Topology``.
    **options
        Keyword options passed to ``build`` (each topology documents its own).

    Returns
    -------
    Topology

    Raises
    ------
    TopologyError
        Unknown name (the message lists the available ones), missing file, a
        module without a callable ``build``, an option ``build`` does not
        accept, ``build`` returning something that is not a Topology, or the
        module's code raising (``SystemExit`` included) on import or in ``build``.
    """
    if not isinstance(name_or_path, str | os.PathLike):
        raise TopologyError(
            f"load: name_or_path must be a topology name or a path, got {name_or_path!r}"
        )
    if is_path(name_or_path):
        path = Path(name_or_path)
        where = f"topology file {str(path)!r}"
        module = _import_file(path)
    else:
        names = available()
        if name_or_path not in names:
            raise TopologyError(f"unknown topology {name_or_path!r}; available: {list(names)}")
        where = f"topology module 'gripper_topologies.{name_or_path}'"
        module = importlib.import_module(f"{__name__}.{name_or_path}")
    build = getattr(module, "build", None)
    if not callable(build):
        raise TopologyError(f"{where} does not define a function build(**options) -> Topology")
    try:
        inspect.signature(build).bind(**options)
    except TypeError as exc:
        raise TopologyError(f"{where}: build() does not accept options {options}: {exc}") from exc
    except ValueError:  # no signature available (builtin); let the call decide
        pass
    try:
        topology = build(**options)
    except TopologyError:
        raise
    except (Exception, SystemExit) as exc:  # user code (or a package topology's own check)
        raise TopologyError(f"{where}: build() raised {_described(exc)}") from exc
    if not isinstance(topology, Topology):
        raise TopologyError(
            f"{where}: build() must return a codesign.kinematics.Topology,"
            f" got {type(topology).__name__}"
        )
    return topology


_PROBE_MARK = "@@codesign-topology-probe@@"
_PROBE_SCRIPT = f"""
import json, sys
path, options = sys.argv[1], json.loads(sys.argv[2])
try:
    import gripper_topologies
    t = gripper_topologies.load(path, **options)
    answer = {{"ok": True, "name": t.name, "pads": t.n_pads, "joints": t.n_joints}}
except BaseException as exc:
    answer = {{"ok": False, "error": " ".join(str(exc).split()) or type(exc).__name__}}
sys.stdout.flush()
print("\\n{_PROBE_MARK}" + json.dumps(answer), flush=True)
"""


def probe(path: str | os.PathLike[str], timeout: float | None = None, **options: object) -> None:
    """Import a user's topology module and call its ``build`` in a separate interpreter.

    The module's code runs in a child Python process (same interpreter, same
    ``sys.path`` as this one), so whatever it does — raise, call ``sys.exit``,
    ``os._exit``, crash the interpreter, loop forever — the caller survives and
    gets one :class:`~codesign.errors.TopologyError` saying what happened. The
    answer is cached per process for the file's path, size and modification
    time and the options.

    Parameters
    ----------
    path : str or path-like
        The ``.py`` file.
    timeout : float, optional
        Seconds to wait; default :data:`PROBE_TIMEOUT`.
    **options
        Keyword options of ``build`` (JSON-serialisable: numbers, strings,
        booleans, arrays of them).

    Raises
    ------
    TopologyError
        The file is missing, or the module fails in any of the ways above, or
        ``build`` does not return a Topology.
    """
    file = Path(path).resolve()
    if not file.is_file():
        raise TopologyError(f"topology file {str(path)!r} does not exist")
    stat = file.stat()
    try:
        text = json.dumps(options, sort_keys=True)
    except (TypeError, ValueError) as exc:
        raise TopologyError(f"topology file {str(path)!r}: options {options!r}: {exc}") from None
    limit = PROBE_TIMEOUT if timeout is None else float(timeout)
    error = _probe(str(file), stat.st_size, stat.st_mtime_ns, text, limit)
    if error:
        raise TopologyError(f"topology file {str(path)!r}: {error}")


@functools.lru_cache(maxsize=64)
def _probe(file: str, _size: int, _mtime: int, options: str, timeout: float) -> str:
    """The probe's error text ("" when the module built a Topology)."""
    here = str(Path(__file__).resolve().parents[1])
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (here, env.get("PYTHONPATH", "")) if p)
    try:
        done = subprocess.run(
            [sys.executable, "-c", _PROBE_SCRIPT, file, options],
            capture_output=True, text=True, timeout=timeout, env=env, check=False,
            stdin=subprocess.DEVNULL,
        )  # fmt: skip
    except subprocess.TimeoutExpired:
        return f"importing it and calling build() did not finish within {timeout:g} s"
    except OSError as exc:
        return f"cannot start a Python process to try it: {exc}"
    for line in reversed(done.stdout.splitlines()):
        if line.startswith(_PROBE_MARK):
            answer = json.loads(line[len(_PROBE_MARK) :])
            return "" if answer["ok"] else answer["error"].removeprefix(
                f"topology file {file!r}: ").removeprefix(f"topology file {file!r} ")  # fmt: skip
    code = done.returncode
    if code < 0:
        try:
            name = signal.Signals(-code).name
        except ValueError:
            name = f"signal {-code}"
        return f"importing it or calling build() crashed the Python process ({name})"
    last = (done.stderr.strip().splitlines() or [""])[-1]
    tail = f": {' '.join(last.split())[:200]}" if last else ""
    return (f"importing it or calling build() ended the Python process with exit status "
            f"{code} before build() returned (sys.exit or os._exit in the module?)"
            f"{tail}")  # fmt: skip
