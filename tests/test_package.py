"""Tests of the package itself: lazy subpackages, the error family, the floors' imports."""

from __future__ import annotations

import ast
import functools
import subprocess
import sys
from pathlib import Path

import pytest

import codesign
from codesign import errors

PACKAGE = Path(codesign.__file__).resolve().parent


def test_import_codesign_as_cds_reaches_the_documented_subpackages_lazily():
    code = (
        "import sys, codesign as cds\n"
        "assert 'codesign.results' not in sys.modules\n"
        "cds.results.open; cds.nlp.build_nlp; cds.app.run_study; cds.scenario.force_stage\n"
        "assert 'codesign.results' in sys.modules\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        _ = codesign.nope


def test_every_error_of_the_family_is_a_value_error_for_stdlib_callers():
    for name in errors.__all__:
        cls = getattr(errors, name)
        assert issubclass(cls, errors.CodesignError), name
        if cls not in (errors.CodesignError, errors.RunInterrupted):  # not a bad value
            assert issubclass(cls, ValueError), name


@functools.cache
def _nodes(path: Path) -> tuple[ast.AST, ...]:
    """Every node of a source file's syntax tree (parsed once for the module's tests)."""
    return tuple(ast.walk(ast.parse(path.read_text())))


def _imports(path: Path):
    """``(module, names)`` of every import of codesign in ``path``, also inside functions."""
    for node in _nodes(path):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("codesign"):
            yield node.module, [a.name for a in node.names]
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("codesign"):
                    yield alias.name, []


def test_no_module_raises_a_bare_value_error_on_purpose():
    offenders = []
    for path in PACKAGE.rglob("*.py"):
        for node in _nodes(path):
            if isinstance(node, ast.Raise) and isinstance(node.exc, ast.Call):
                func = node.exc.func
                if isinstance(func, ast.Name) and func.id == "ValueError":
                    offenders.append(f"{path.relative_to(PACKAGE)}:{node.lineno}")
    assert not offenders, offenders


def test_only_the_results_package_uses_h5py():
    users = [p.relative_to(PACKAGE).as_posix() for p in PACKAGE.rglob("*.py")
             if "import h5py" in p.read_text()]  # fmt: skip
    assert users and all(u.startswith("results/") for u in users), users


SHARED_PRIVATE = ("_runtime", "_util")
"""The top-level private modules every floor may import: helpers and the process's runtime."""


def test_the_top_level_private_modules_are_the_shared_homes_only():
    found = sorted(
        p.name.removesuffix(".py")
        for p in PACKAGE.iterdir()
        if p.name.startswith("_") and not p.name.startswith("__")
        and (p.suffix == ".py" or (p / "__init__.py").exists())
    )  # fmt: skip
    assert found == sorted(SHARED_PRIVATE)


def test_no_package_imports_another_packages_private_names():
    bad = []
    for path in PACKAGE.rglob("*.py"):
        rel = path.relative_to(PACKAGE)
        own = rel.parts[0].removesuffix(".py")
        for module, names in _imports(path):
            parts = module.split(".")
            other = parts[1] if len(parts) > 1 else ""
            if other == "":  # from codesign import x: a top-level private module is a name
                private = any(
                    n.startswith("_") and not n.startswith("__") and n not in SHARED_PRIVATE
                    for n in names
                )
            elif other in (own, "errors", *SHARED_PRIVATE):
                continue
            else:
                private = (
                    other.startswith("_")
                    or any(p.startswith("_") for p in parts[2:])
                    or any(n.startswith("_") for n in names)
                )
            if private:
                bad.append(f"{rel}: from {module} import {', '.join(names)}")
    assert not bad, bad


def test_the_layering_check_sees_a_top_level_private_import(tmp_path):
    probe = tmp_path / "probe.py"
    probe.write_text("from codesign import _signals\nimport codesign._controller\n")
    seen = list(_imports(probe))
    assert seen == [("codesign", ["_signals"]), ("codesign._controller", [])]


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _import_graph() -> dict[str, set[str]]:
    """Module → the codesign modules it imports (at the top or inside functions)."""
    modules = {_module_name(p): p for p in PACKAGE.rglob("*.py")}
    graph = {}
    for name, path in modules.items():
        edges = set()
        for module, names in _imports(path):
            for target in [f"{module}.{n}" for n in names] or [module]:
                while target not in modules and "." in target:
                    target = target.rsplit(".", 1)[0]
                edges.add(target)
        graph[name] = edges - {name}
    return graph


def _circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index, low, stack, found = {}, {}, [], []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while component[-1:] != [v]:
                component.append(stack.pop())
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_no_import_circle_among_the_packages_modules():
    graph = _import_graph()
    assert "codesign.app.stored" in graph["codesign.app.show"]  # the walk sees lazy imports
    assert _circles(graph) == []


def test_the_circle_search_finds_a_circle():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert _circles(graph) == [["a", "b", "c"]]


LOWER = ("contact", "kinematics", "objects", "model", "stability", "forces", "nlp", "scenario",
         "planning", "synthesis", "maps", "results", "plots", "parallel", "study")  # fmt: skip


def test_no_lower_floor_imports_the_application_or_the_cli():
    bad = []
    for floor in LOWER:
        paths = (
            [PACKAGE / f"{floor}.py"]
            if (PACKAGE / f"{floor}.py").exists()
            else list((PACKAGE / floor).rglob("*.py"))
        )
        for path in paths:
            for module, _ in _imports(path):
                if module.startswith(("codesign.app", "codesign.cli")):
                    bad.append(f"{path.relative_to(PACKAGE)}: {module}")
    assert not bad, bad


def _pyproject() -> dict:
    import tomllib

    with open(PACKAGE.parent / "pyproject.toml", "rb") as fh:
        return tomllib.load(fh)


def test_pyproject_lists_every_package_and_ships_the_studies_folder_as_package_data():
    tool = _pyproject()["tool"]["setuptools"]
    root = PACKAGE.parent
    on_disk = {
        ".".join(p.parent.relative_to(root).parts)
        for top in ("codesign", "gripper_topologies")
        for p in (root / top).rglob("__init__.py")
    }
    assert set(tool["packages"]) == on_disk | {"codesign.studies_data"}
    assert tool["package-dir"] == {"codesign.studies_data": "studies"}
    assert tool["package-data"]["codesign.studies_data"] == ["*.toml"]
    from importlib import resources

    shipped = sorted(e.name for e in resources.files("codesign.studies_data").iterdir()
                     if e.name.endswith(".toml"))  # fmt: skip
    assert shipped == sorted(p.name for p in (root / "studies").glob("*.toml")) and shipped


def test_the_licence_is_one_osi_licence_named_alike_everywhere():
    project = _pyproject()["project"]
    root = PACKAGE.parent
    assert project["license"] == "BSD-3-Clause" and project["license-files"] == ["LICENSE"]
    text = (root / "LICENSE").read_text(encoding="utf-8")
    assert text.startswith("BSD 3-Clause License") and "the codesign developers" in text
    assert project["authors"] == [{"name": "the codesign developers"}]
    assert set(project["urls"]) >= {"Homepage", "Documentation", "Source", "Issues"}
    assert "Intended Audience :: Science/Research" in project["classifiers"]


def test_citation_cff_is_valid_cff_1_2_0_and_cites_each_source_work_with_a_title():
    import json

    import jsonschema
    import yaml

    root = PACKAGE.parent
    schema = json.loads((root / "tests" / "data" / "citation_cff_1.2.0_schema.json").read_text())
    data = yaml.safe_load((root / "CITATION.cff").read_text(encoding="utf-8"))
    validator = jsonschema.Draft7Validator(schema, format_checker=jsonschema.FormatChecker())
    errors_found = [f"{list(e.path)}: {e.message}" for e in validator.iter_errors(data)]
    assert not errors_found, errors_found
    assert data["cff-version"] == "1.2.0" and data["license"] == _pyproject()["project"]["license"]
    assert data["version"] == _pyproject()["project"]["version"]
    refs = data["references"]
    assert len(refs) == 5
    for ref in refs:
        assert ref["title"].strip() and ref["authors"], ref
    titles = [r["title"] for r in refs]
    assert "Model-Based Automatic Generation of Grasping Regions" in titles
    assert "Grasp planning for a reconfigurable parallel robot with an underactuated arm " \
        "structure" in titles  # fmt: skip
