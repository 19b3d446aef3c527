"""Gripper topologies: one small module per topology, each a ``build(**options)`` factory.

A topology module describes joints, links and contact pads with design
dimensions (nominal values and bounds) and returns a frozen
:class:`codesign.kinematics.Topology`; it holds no solver code. Users may write
their own module (any ``.py`` file defining ``build``) and pass its path
wherever a topology name is accepted.

Import convention::

    import codesign as cds
    import gripper_topologies

    topology = gripper_topologies.load("whole_arm_2r")
"""

from __future__ import annotations

import importlib
import importlib.util
import inspect
import os
import pkgutil
import sys
from pathlib import Path
from types import ModuleType

from codesign.errors import TopologyError
from codesign.kinematics import Topology

__all__ = ["available", "load"]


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


def _is_path(name_or_path: str | os.PathLike[str]) -> bool:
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
    except Exception as exc:
        sys.modules.pop(mod_name, None)
        raise TopologyError(
            f"topology file {str(path)!r} failed to import: {type(exc).__name__}: {exc}"
        ) from exc
    return module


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
        accept, or ``build`` returning something that is not a Topology.
    """
    if not isinstance(name_or_path, str | os.PathLike):
        raise TopologyError(
            f"load: name_or_path must be a topology name or a path, got {name_or_path!r}"
        )
    if _is_path(name_or_path):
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
    topology = build(**options)
    if not isinstance(topology, Topology):
        raise TopologyError(
            f"{where}: build() must return a codesign.kinematics.Topology,"
            f" got {type(topology).__name__}"
        )
    return topology
