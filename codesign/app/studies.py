"""``codesign studies`` and ``codesign init``: the shipped studies and topologies, copied.

The study files that come with codesign are package data of
``codesign.studies_data`` (in a source checkout, the folder ``studies/``: one
copy, which ``pyproject.toml`` maps to that package), so they are in every
wheel; the gripper topologies are the modules of :mod:`gripper_topologies`.
:func:`shipped` lists both, each with a one-line description (a study's
``description`` key, a topology module's first docstring line), read as text:
listing imports and runs nothing. :func:`init` copies one into a folder, where
the user edits and runs it (``codesign init whole_arm_ellipse`` then ``codesign
run whole_arm_ellipse.toml``); a copied topology module is a start for one's
own, given to a study by its path (``gripper.topology = "my_gripper.py"``).

Import convention::

    import codesign as cds
    for item in cds.app.studies.shipped():
        print(item.kind, item.name, item.description)
    path = cds.app.studies.init("whole_arm_ellipse", "my_study.toml")
"""

from __future__ import annotations

import ast
import os
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from codesign.errors import ArgumentError

__all__ = ["STUDIES_PACKAGE", "TOPOLOGIES_PACKAGE", "Shipped", "init", "listing", "shipped"]

STUDIES_PACKAGE = "codesign.studies_data"
"""The package whose ``*.toml`` data files are the shipped studies."""
TOPOLOGIES_PACKAGE = "gripper_topologies"
"""The package whose public modules are the shipped gripper topologies."""


@dataclass(frozen=True)
class Shipped:
    """A study or topology that comes with codesign.

    Attributes
    ----------
    kind : str
        ``"study"`` or ``"topology"``.
    name : str
        What :func:`init` takes: the study's file name without ``.toml``, the
        topology's module name (also its name in ``gripper.topology``).
    file : str
        The file :func:`init` writes by default (``<name>.toml`` or ``<name>.py``).
    description : str
        One line: the study's ``description`` key, the module's first docstring line.
    """

    kind: str
    name: str
    file: str
    description: str

    def text(self) -> str:
        """The shipped file's text (UTF-8)."""
        package = STUDIES_PACKAGE if self.kind == "study" else TOPOLOGIES_PACKAGE
        return resources.files(package).joinpath(self.file).read_text(encoding="utf-8")


def _one_line(text: str) -> str:
    return " ".join(text.split())


def _study(entry) -> Shipped:
    name = entry.name.removesuffix(".toml")
    try:
        data = tomllib.loads(entry.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError):  # a broken shipped file: still listed
        data = {}
    description = data.get("description")
    text = _one_line(description) if isinstance(description, str) else ""
    return Shipped("study", name, entry.name, text or "(no description)")


def _topology(entry) -> Shipped:
    name = entry.name.removesuffix(".py")
    try:
        doc = ast.get_docstring(ast.parse(entry.read_text(encoding="utf-8"))) or ""
    except (SyntaxError, UnicodeDecodeError):
        doc = ""
    first = _one_line(doc.strip().split("\n\n")[0]) if doc.strip() else ""
    return Shipped("topology", name, entry.name, first or "(no description)")


def shipped() -> tuple[Shipped, ...]:
    """The shipped studies, then the shipped topologies, each sorted by name.

    Returns
    -------
    tuple of Shipped
    """
    studies = [
        _study(e) for e in resources.files(STUDIES_PACKAGE).iterdir()
        if e.name.endswith(".toml") and e.is_file()
    ]  # fmt: skip
    topologies = [
        _topology(e) for e in resources.files(TOPOLOGIES_PACKAGE).iterdir()
        if e.name.endswith(".py") and not e.name.startswith("_") and e.is_file()
    ]  # fmt: skip
    return (*sorted(studies, key=lambda s: s.name), *sorted(topologies, key=lambda t: t.name))


def listing(items: tuple[Shipped, ...] | None = None) -> str:
    """The text of ``codesign studies``: one line per study, then per topology.

    Parameters
    ----------
    items : tuple of Shipped, optional
        Default :func:`shipped`.
    """
    items = shipped() if items is None else items
    width = max((len(i.name) for i in items), default=0)
    lines = []
    for kind, title in (("study", "Studies"), ("topology", "Gripper topologies")):
        group = [i for i in items if i.kind == kind]
        if not group:
            continue
        if lines:
            lines.append("")
        lines.append(f"{title} ({len(group)}):")
        lines.extend(f"  {i.name:<{width}}  {i.description}" for i in group)
    lines += ["", "Copy one into the current folder with `codesign init NAME` "
              "(studies as NAME.toml, topologies as NAME.py)."]  # fmt: skip
    return "\n".join(lines)


def _find(name: str, items: tuple[Shipped, ...]) -> Shipped:
    key = name.strip()
    for suffix in (".toml", ".py"):
        key = key.removesuffix(suffix)
    for item in items:
        if item.name == key:
            return item
    studies = ", ".join(i.name for i in items if i.kind == "study")
    topologies = ", ".join(i.name for i in items if i.kind == "topology")
    raise ArgumentError(
        f"unknown study or topology {name!r}; shipped studies: {studies}; "
        f"topologies: {topologies} (codesign studies describes them)"
    )


def init(name: str, out: str | os.PathLike | None = None, *, force: bool = False) -> Path:
    """Copy a shipped study (``NAME.toml``) or topology module (``NAME.py``) to a file.

    Parameters
    ----------
    name : str
        A name from :func:`shipped` (a trailing ``.toml`` or ``.py`` is ignored).
    out : path-like, optional
        The file to write, or an existing folder to write ``<name>.toml`` (``.py``)
        into; default the current folder.
    force : bool
        Replace an existing file.

    Returns
    -------
    Path
        The file written.

    Raises
    ------
    codesign.errors.ArgumentError
        An unknown name (the message lists the known ones), a target that exists
        without ``force`` or is a folder's name that does not exist as a folder.
    OSError
        The file cannot be written.
    """
    items = shipped()
    item = _find(name, items)
    target = Path.cwd() if out is None else Path(out)
    if target.is_dir():
        target = target / item.file
    elif out is not None and str(out).endswith(("/", os.sep)):
        raise ArgumentError(f"--out {str(out)!r} is not an existing folder")
    if target.exists() and not force:
        raise ArgumentError(
            f"{str(target)!r} exists; pass --force to replace it (or --out another path)"
        )
    if target.exists() and target.is_dir():
        raise ArgumentError(f"{str(target)!r} is a folder")
    target.write_text(item.text(), encoding="utf-8")
    return target
