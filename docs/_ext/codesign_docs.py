"""Sphinx directives that generate reference pages from the code itself.

``.. codesign-cli::`` renders every verb of :func:`codesign.cli.build_parser`
(its ``--help``), so a new verb appears without editing the docs.
``.. codesign-study-schema::`` renders every table and key a study file accepts,
read from the dataclasses :func:`codesign.study.load` validates against (the
keys it accepts, their defaults and their docstrings), so the page cannot drift
from the schema.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import textwrap
from pathlib import Path

from docutils import nodes
from docutils.statemachine import StringList
from sphinx.util.docutils import SphinxDirective
from sphinx.util.nodes import nested_parse_with_titles

HELP_WIDTH = 88
"""Columns of the rendered ``--help`` texts."""


def _depends(directive: SphinxDirective, *modules: str) -> None:
    """Rebuild the page when the source of any of ``modules`` (or its package) changes."""
    import importlib

    for name in modules:
        path = Path(importlib.import_module(name).__file__)
        for file in path.parent.glob("*.py") if path.name == "__init__.py" else [path]:
            directive.env.note_dependency(str(file))


def _parse(directive: SphinxDirective, lines: list[str]) -> list[nodes.Node]:
    node = nodes.section()
    node.document = directive.state.document
    nested_parse_with_titles(directive.state, StringList(lines, "<codesign-docs>"), node)
    return node.children


def _literal(text: str) -> list[str]:
    return [".. code-block:: text", "", *("    " + line for line in text.splitlines()), ""]


def verbs(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    """The sub-commands of ``parser``: verb name -> its parser, in ``--help`` order."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices.items())
    return {}


def _help(parser: argparse.ArgumentParser) -> str:
    old = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = str(HELP_WIDTH)
    try:
        return parser.format_help()
    finally:
        if old is None:
            os.environ.pop("COLUMNS", None)
        else:
            os.environ["COLUMNS"] = old


class CliDirective(SphinxDirective):
    """Every verb of the ``codesign`` command line, from its argparse parser."""

    has_content = False

    def run(self) -> list[nodes.Node]:
        from codesign.cli import build_parser

        _depends(self, "codesign.cli")
        parser = build_parser()
        lines = ["The command", "-----------", "", *_literal(_help(parser))]
        for name, sub in verbs(parser).items():
            title = f"codesign {name}"
            lines += [f".. _cli-{name}:", "", title, "-" * len(title), ""]
            lines += _literal(_help(sub))
        return _parse(self, lines)


def _default(f: dataclasses.Field) -> str:
    if f.default is not dataclasses.MISSING:
        value = f.default
    elif f.default_factory is not dataclasses.MISSING:
        value = f.default_factory()
    else:
        return "required"
    if value is None:
        return "optional"
    if isinstance(value, tuple):
        value = list(value)
    return f"``{value!r}``"


def schema() -> list[tuple[str, type, tuple[str, ...]]]:
    """The study tables as (TOML header, dataclass, its keys), in the loader's own terms."""
    from codesign.study import FamilySpec
    from codesign.study import _study as st

    tables = {
        "object": st.ObjectSpec,
        "family": FamilySpec,
        "contact": st.ContactSpec,
        "gripper": st.GripperSpec,
        "control": st.ControlSpec,
        "loads": st.LoadsSpec,
        "search": st.SearchSpec,
        "solver": st.SolverSpec,
        "maps": st.MapsSpec,
        "output": st.OutputSpec,
    }
    out = []
    for key in st._TOP_KEYS:
        if key in tables:
            cls = tables[key]
            keys = st._keys(cls)
            if cls is st.GripperSpec:
                keys = tuple(k for k in keys if k != "dimensions")
            if cls is st.SolverSpec:
                keys = tuple(k for k in keys if k != "options")
            out.append((key, cls, keys))
            if cls is st.GripperSpec:
                dims = tuple(k for k in st._keys(st.DimensionSpec) if k != "name")
                out.append(("gripper.dimensions.<name>", st.DimensionSpec, dims))
    return out


def top_keys() -> tuple[str, ...]:
    """The top-level keys that are not tables (``name``, ``description``)."""
    from codesign.study import _study as st

    return tuple(k for k in st._TOP_KEYS if k in ("name", "description"))


def _values(doc: str) -> str:
    """``:data:`NAME``` of a tuple of strings in :mod:`codesign.study` replaced by its values."""
    import re

    import codesign.study

    def spell(m):
        value = getattr(codesign.study, m.group(1), None)
        if isinstance(value, tuple) and all(isinstance(v, str) for v in value):
            return ", ".join(f'``"{v}"``' for v in value)
        return m.group(0)

    return re.sub(r":data:`~?(?:codesign\.study\.)?([A-Z_]+)`", spell, doc)


def _field_doc(cls: type, name: str) -> str:
    from codesign.study import _study as st

    doc = st._field_doc(cls, name)
    if doc:
        return _values(doc)
    if name in ("fixed", "unlisted"):  # GripperSpec's InitVars
        from codesign.study import GripperSpec

        text = GripperSpec.__doc__ or ""
        for para in text.split("\n\n"):
            if f"``{name}``" in para:
                return " ".join(para.split())
    return ""


class StudySchemaDirective(SphinxDirective):
    """Every table and key of a study file, from the dataclasses the loader validates."""

    has_content = False

    def run(self) -> list[nodes.Node]:
        from codesign.study import _study as st

        _depends(self, "codesign.study")
        lines = ["Top-level keys", "--------------", ""]
        for key in top_keys():
            doc = _field_doc(st.Study, key)
            lines += [f"``{key}``", f"    {doc}", ""]
        for header, cls, keys in schema():
            title = f"[{header}]"
            lines += [f".. _study-{header.split('.')[0]}-{cls.__name__}:", "", title]
            lines += ["-" * len(title), ""]
            first = textwrap.dedent((cls.__doc__ or "").split("\n\n")[0]).strip()
            lines += [
                " ".join(first.split()),
                "",
                f"Validated by :class:`codesign.study.{cls.__name__}`.",
                "",
            ]
            fields = {f.name: f for f in dataclasses.fields(cls)}
            lines += [".. list-table::", "   :header-rows: 1", "   :widths: 20 20 60", ""]
            lines += ["   * - key", "     - default", "     - meaning"]
            for key in keys:
                default = _default(fields[key]) if key in fields else "—"
                doc = _field_doc(cls, key) or "(see the class)"
                lines += [f"   * - ``{key}``", f"     - {default}", f"     - {doc}"]
            lines.append("")
            if cls is st.SolverSpec:
                lines += [
                    "Every other key of ``[solver]`` is a CasADi ``nlpsol`` option, passed",
                    'verbatim; IPOPT\'s own options take the quoted ``"ipopt."`` prefix,',
                    'e.g. ``"ipopt.tol" = 1e-8``.',
                    "",
                ]
        return _parse(self, lines)


class FigureScraper:
    """A sphinx-gallery image scraper for the figures :mod:`codesign.plots` returns.

    Those are :class:`matplotlib.figure.Figure` objects that pyplot does not manage
    (so that a library call never opens a window), which the default scraper cannot
    see. After each code block this saves every such figure bound to a name of the
    example's globals that was not saved before, in the order of the names.
    """

    def __init__(self) -> None:
        self.seen: dict[str, list] = {}  # the figures themselves: an id() could be reused

    def __repr__(self) -> str:
        return "FigureScraper()"

    def __call__(self, block, block_vars, gallery_conf):
        from matplotlib.figure import Figure
        from sphinx_gallery.scrapers import figure_rst

        src = str(block_vars.get("src_file", ""))
        seen = self.seen.setdefault(src, [])
        paths = []
        for value in list(block_vars["example_globals"].values()):
            if not isinstance(value, Figure) or any(value is f for f in seen):
                continue
            seen.append(value)
            if value.canvas.manager is not None:  # pyplot's: the matplotlib scraper saves it
                continue
            path = next(block_vars["image_path_iterator"])
            value.savefig(path, dpi=110)
            paths.append(path)
        return figure_rst(paths, gallery_conf["src_dir"])


def shape_keys() -> dict[str, tuple[str, ...]]:
    """Each value of ``object.shape`` and the parameter keys it takes (the loader's table)."""
    from codesign.study import _tables

    return {shape: tuple(_tables._SHAPE_KEYS[shape]) for shape in _tables.SHAPES}


class ShapeKeysDirective(SphinxDirective):
    """The object shapes and their keys, from the table the study loader checks."""

    has_content = False

    def run(self) -> list[nodes.Node]:
        from codesign.study import ObjectSpec

        _depends(self, "codesign.study")
        lines = [".. list-table::", "   :header-rows: 1", "   :widths: 18 22 60", ""]
        lines += ["   * - ``shape``", "     - keys", "     - meaning"]
        for shape, keys in shape_keys().items():
            docs = "; ".join(f"``{k}``: {_field_doc(ObjectSpec, k)}" for k in keys)
            cls = {"circle": "Circle", "ellipse": "Ellipse", "superellipse": "SuperEllipse",
                   "polygon": "Polygon", "spline": "SplineShape"}.get(shape)  # fmt: skip
            ref = f" (:class:`codesign.objects.{cls}`)" if cls else ""
            lines += [f'   * - ``"{shape}"``{ref}', "     - " + ", ".join(f"``{k}``" for k in keys),
                      f"     - {docs}"]  # fmt: skip
        lines.append("")
        return _parse(self, lines)


def setup(app):
    app.add_directive("codesign-cli", CliDirective)
    app.add_directive("codesign-study-schema", StudySchemaDirective)
    app.add_directive("codesign-shape-keys", ShapeKeysDirective)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
