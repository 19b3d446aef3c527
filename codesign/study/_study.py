"""The whole study: cross-table checks, loading from TOML and writing it back (private).

Import convention::

    import codesign as cds
    from codesign import study

    s = study.load("studies/whole_arm_ellipse.toml")
"""

from __future__ import annotations

import dataclasses
import itertools
import os
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from codesign.errors import StudyError
from codesign.kinematics import Topology
from codesign.model import Controller
from codesign.study._bounds import check_work, output_warnings, plausibility
from codesign.study._checks import (
    MAX_NESTING,
    MAX_STUDY_BYTES,
    InvalidStudyKey,
    _free_text,
    _kind,
    _label,
    _suggest,
    _toml_key,
    _toml_value,
    check_document,
)
from codesign.study._family import family_members
from codesign.study._options import (
    ControlSpec,
    LoadsSpec,
    MapsSpec,
    OutputSpec,
    SearchSpec,
    SolverSpec,
)
from codesign.study._tables import (
    ContactSpec,
    DimensionSpec,
    GripperSpec,
    ObjectSpec,
    _is_topology_path,
)

__all__ = ["Study", "canonical", "dumps", "load", "loads"]


@dataclass(frozen=True, kw_only=True)
class Study:
    """A whole design study: one dataclass per table, plus the file it came from.

    Creation resolves the defaults that depend on other tables (``name``,
    ``search.k``, ``maps.sections``, ``output.path``/``figures``), checks the
    tables against each other and the work against the bounds of
    :data:`codesign.study.MAX_SOLVES` and :data:`codesign.study.MAX_MAP_POINTS`
    (the estimate in the message). ``path`` and ``source_text`` do not take part
    in equality.
    """

    objects: tuple[ObjectSpec, ...]
    """The objects (``[object]`` or ``[[object]]``); one gripper is designed for all."""
    contact: ContactSpec
    """``[contact]``."""
    gripper: GripperSpec
    """``[gripper]``."""
    control: ControlSpec = field(default_factory=ControlSpec)
    """``[control]``."""
    loads: LoadsSpec = field(default_factory=LoadsSpec)
    """``[loads]``."""
    search: SearchSpec = field(default_factory=SearchSpec)
    """``[search]``."""
    solver: SolverSpec = field(default_factory=SolverSpec)
    """``[solver]``."""
    maps: MapsSpec = field(default_factory=MapsSpec)
    """``[maps]``."""
    output: OutputSpec = field(default_factory=OutputSpec)
    """``[output]``."""
    name: str | None = None
    """Study name (file names of the results); default the study file's stem, or ``"study"``."""
    description: str = ""
    """Free text."""
    path: Path | None = field(default=None, compare=False)
    """The study file (None for a string); relative input paths were resolved against it."""
    source_text: str = field(default="", compare=False, repr=False)
    """The verbatim TOML text the study was loaded from ("" if built in Python)."""

    def __post_init__(self) -> None:
        put = object.__setattr__
        put(self, "objects", tuple(self.objects))
        if not self.objects or not all(isinstance(o, ObjectSpec) for o in self.objects):
            raise InvalidStudyKey("object", None, "needs at least one object (ObjectSpec)")
        seen: set[str] = set()
        for i, o in enumerate(self.objects):
            if o.name in seen:
                raise InvalidStudyKey(f"object[{i}].name", o.name, "duplicate object name")
            seen.add(o.name)
        for key, cls in (
            ("contact", ContactSpec),
            ("gripper", GripperSpec),
            ("control", ControlSpec),
            ("loads", LoadsSpec),
            ("search", SearchSpec),
            ("solver", SolverSpec),
            ("maps", MapsSpec),
            ("output", OutputSpec),
        ):
            if not isinstance(getattr(self, key), cls):
                raise InvalidStudyKey(key, None, f"must be a {cls.__name__}")
        name = self.name
        if name is None:
            name = self.path.stem if self.path is not None else "study"
        _label("name", name)
        if os.sep in name:
            raise InvalidStudyKey("name", name, "must be a non-empty name without '/'")
        put(self, "name", name)
        _free_text("description", self.description)
        topo = self.gripper.model
        k = topo.n_pads if self.search.k is None else self.search.k
        if k != topo.n_pads:
            raise InvalidStudyKey(
                "search.k", k, f"topology {topo.name!r} has {topo.n_pads} pads; k must equal it"
            )
        put(self, "search", dataclasses.replace(self.search, k=k))
        gains = self.gain_names
        sections = self.maps.sections
        if sections is None:
            sections = _default_sections(gains)
        for i, pair in enumerate(sections):
            for j, g in enumerate(pair):
                if g not in gains:
                    valid = ", ".join(gains) if gains else "none: the gripper has no joints"
                    raise InvalidStudyKey(
                        f"maps.sections[{i}][{j}]",
                        g,
                        f"not a gain of the {self.control.structure!r} structure"
                        f"{_suggest(g, gains)} (gains: {valid})",
                    )
        put(self, "maps", dataclasses.replace(self.maps, sections=tuple(sections)))
        out = self.output
        path = out.path if out.path is not None else Path("results") / f"{name}.h5"
        figures = out.figures if out.figures is not None else Path("results") / f"{name}_figures"
        put(self, "output", dataclasses.replace(out, path=path, figures=figures))
        check_work(self)

    @property
    def warnings(self) -> tuple[str, ...]:
        """Values outside their plausible physical range, one message each (``key = value: …``).

        See :data:`codesign.study.PLAUSIBLE_RANGES`; and ``[output]`` paths that leave the
        working directory. The CLI prints them on stderr; they do not stop a run.
        """
        return plausibility(self) + output_warnings(self)

    @property
    def topology_module(self) -> Path | None:
        """The user's topology module the study runs (``gripper.topology`` as a path), or None.

        Loading, checking or running such a study executes that Python file.
        """
        topology = self.gripper.topology
        return Path(topology) if _is_topology_path(topology) else None

    @property
    def topology(self) -> Topology:
        """The effective gripper topology (:attr:`GripperSpec.model`)."""
        return self.gripper.model

    @property
    def gain_names(self) -> tuple[str, ...]:
        """Controller gain names for ``control.structure`` and the topology's joints."""
        return Controller(self.control.structure, self.topology.n_joints).gain_names

    @property
    def base_dir(self) -> Path:
        """Directory that relative input paths are resolved against."""
        return self.path.parent if self.path is not None else Path.cwd()

    def summary(self) -> str:
        """One line: objects, topology, contacts, control, dimension cells, samples."""
        n, cells = len(self.objects), self.gripper.n_cells
        gains = f"{self.control.structure} gains" if self.gain_names else "no gains"
        return (
            f"{n} object{'s' * (n != 1)}, topology {self.topology.name}, {self.search.k} contacts,"
            f" {self.contact.law} contact, {gains}, {self.control.stability} stability,"
            f" {len(self.gripper.free_dimensions)} free dimensions in {cells}"
            f" cell{'s' * (cells != 1)}, {self.search.samples} samples"
        )


def _default_sections(gains: tuple[str, ...]) -> tuple[tuple[str, str], ...]:
    if not gains:
        return ()
    if gains == ("kps", "kpas", "kds", "kdas"):
        return (("kpas", "kdas"), ("kps", "kds"))
    return ((gains[0], gains[len(gains) // 2]),)


# ---------------------------------------------------------------------------
# loading
# ---------------------------------------------------------------------------

_REQUIRED_TABLES = ("object", "contact", "gripper")  # [object] or [family]
_TOP_KEYS = (
    "name",
    "description",
    "object",
    "family",
    "contact",
    "gripper",
    "control",
    "loads",
    "search",
    "solver",
    "maps",
    "output",
)


def _keys(cls: type) -> tuple[str, ...]:
    """The TOML keys of a spec dataclass: its init fields (and GripperSpec's InitVars)."""
    names = tuple(f.name for f in dataclasses.fields(cls) if f.init)
    return (*names, "fixed", "unlisted") if cls is GripperSpec else names


def _field_doc(cls: type, name: str) -> str:
    """The attribute docstring of field ``name`` of ``cls`` ("" if unavailable)."""
    import ast
    import inspect
    import textwrap

    try:
        body = ast.parse(textwrap.dedent(inspect.getsource(cls))).body[0].body  # type: ignore[attr-defined]
    except (OSError, TypeError, SyntaxError, IndexError, AttributeError):
        return ""
    for node, doc in itertools.pairwise(body):
        target = getattr(node, "target", None)
        if isinstance(target, ast.Name) and target.id == name:
            value = getattr(doc, "value", None)
            if isinstance(value, ast.Constant) and isinstance(value.value, str):
                return " ".join(value.value.split())
    return ""


def _check_keys(table: Mapping[str, Any], prefix: str, allowed: tuple[str, ...]) -> None:
    for key, value in table.items():
        if key not in allowed:
            hint = _suggest(key, allowed) or f" (valid keys: {', '.join(allowed)})"
            where = f"{prefix}.{_toml_key(key)}" if prefix else _toml_key(key)
            shown = None if isinstance(value, Mapping) else value
            raise InvalidStudyKey(where, shown, f"unknown key{hint}")


def _as_table(value: Any, key: str) -> dict[str, Any]:
    if not isinstance(value, Mapping):
        raise InvalidStudyKey(key, value, f"must be a table [{key}], got {_kind(value)}")
    return dict(value)


def _spec(cls: type, table: Mapping[str, Any], prefix: str, **extra: Any) -> Any:
    """Check ``table``'s keys against ``cls`` and build it (missing keys named with their doc)."""
    _check_keys(table, prefix, tuple(k for k in _keys(cls) if k not in extra))
    for f in dataclasses.fields(cls):
        required = f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
        if f.init and required and f.name not in table and f.name not in extra:
            doc = _field_doc(cls, f.name)
            raise InvalidStudyKey(
                f"{prefix}.{f.name}", None, "missing required key" + (f" ({doc})" if doc else "")
            )
    return cls(**table, **extra)


def _relative(base_dir: Path, value: Any) -> Any:
    """``value`` made absolute against ``base_dir`` if it is a relative path string."""
    if isinstance(value, str) and value and not Path(value).is_absolute():
        return str(base_dir / value)
    return value


def _objects(raw: Any, base_dir: Path, family: Any = None) -> tuple[ObjectSpec, ...]:
    """The ``[object]`` / ``[[object]]`` entries, then every ``[[family]]``'s members."""
    entries = []
    if isinstance(raw, Mapping):
        entries = [("object", raw, "object")]
    elif isinstance(raw, list) and raw:
        entries = [(f"object[{i}]", t, f"object{i}") for i, t in enumerate(raw)]
    elif raw is not None or family is None:
        raise InvalidStudyKey(
            "object", raw, "must be a table [object] or a non-empty array of tables [[object]]"
        )
    members = () if family is None else family_members(family)
    out = []
    for prefix, table, default_name in entries:
        table = _as_table(table, prefix)
        table.setdefault("name", default_name)
        if "csv" in table:
            table["csv"] = _relative(base_dir, table["csv"])
        try:
            out.append(_spec(ObjectSpec, table, "object"))
        except InvalidStudyKey as exc:
            raise exc.located(None, "object", prefix) from None
    for prefix, table in members:
        if "csv" in table:
            table["csv"] = _relative(base_dir, table["csv"])
        try:
            out.append(_spec(ObjectSpec, table, "object"))
        except InvalidStudyKey as exc:  # a base key, as drawn for this member
            raise InvalidStudyKey(exc.key.replace("object", f"{prefix}.base", 1), exc.value,
                                  f"{exc.reason} (member {table['name']})") from None  # fmt: skip
    return tuple(out)


def _gripper(raw: Any, base_dir: Path) -> GripperSpec:
    table = _as_table(raw, "gripper")
    _check_keys(table, "gripper", _keys(GripperSpec))
    dims = []
    for name, dim in _as_table(table.pop("dimensions", {}), "gripper.dimensions").items():
        prefix = f"gripper.dimensions.{_toml_key(name)}"
        if not isinstance(dim, Mapping):
            raise InvalidStudyKey(
                prefix,
                dim,
                f"must be a table [{prefix}] with lower and upper; to fix the dimension"
                f" write [gripper.fixed] {_toml_key(name)} = value",
            )
        dims.append(_spec(DimensionSpec, dim, prefix, name=name))
    for key in ("options", "fixed"):
        if key in table:
            table[key] = _as_table(table[key], f"gripper.{key}")
    if isinstance(table.get("topology"), str) and _is_topology_path(table["topology"]):
        table["topology"] = _relative(base_dir, table["topology"])
    return _spec(GripperSpec, table, "gripper", dimensions=tuple(dims))


def _build(data: dict[str, Any], text: str, path: Path | None, base_dir: Path) -> Study:
    _check_keys(data, "", _TOP_KEYS)
    missing = [t for t in _REQUIRED_TABLES if t not in data
               and not (t == "object" and "family" in data)]  # fmt: skip
    if missing:
        also = f" (also missing: {', '.join(f'[{t}]' for t in missing[1:])})" if missing[1:] else ""
        raise InvalidStudyKey(missing[0], None, f"missing required table [{missing[0]}]{also}")
    specs: dict[str, Any] = {
        "objects": _objects(data.get("object"), base_dir, data.get("family")),
        "contact": _spec(ContactSpec, _as_table(data["contact"], "contact"), "contact"),
        "gripper": _gripper(data["gripper"], base_dir),
    }
    for key, cls in (
        ("control", ControlSpec),
        ("loads", LoadsSpec),
        ("search", SearchSpec),
        ("maps", MapsSpec),
        ("output", OutputSpec),
    ):
        if key in data:
            specs[key] = _spec(cls, _as_table(data[key], key), key)
    if "solver" in data:
        specs["solver"] = SolverSpec(options=_as_table(data["solver"], "solver"))
    for key in ("name", "description"):
        if key in data:
            specs[key] = data[key]
    return Study(**specs, path=path, source_text=text)


def loads(text: str, source: str = "<string>", base_dir: str | os.PathLike | None = None, *,
          topology_file: str | os.PathLike | None = None) -> Study:  # fmt: skip
    """Parse and validate a study from TOML text.

    Parameters
    ----------
    text : str
        The TOML document.
    source : str, optional
        Name used in error messages.
    base_dir : path-like, optional
        Directory that relative input paths (``object.csv``, a topology module)
        are resolved against; default the current directory.
    topology_file : path-like, optional
        A ``.py`` file to load the topology module from instead of the one
        ``gripper.topology`` names, when that names a module by path (a results
        file's stored copy of it: :func:`codesign.app.stored.load_study`); ignored
        for a topology named by name. The module runs like the named one would.

    Returns
    -------
    Study

    Raises
    ------
    StudyError
        Invalid TOML (with tomllib's line and column) or an invalid study
        (:class:`InvalidStudyKey`: the source, the dotted key, the value, the reason).
    """
    base = Path.cwd() if base_dir is None else Path(base_dir)
    return _parse(text, source, None, base, topology_file)


def load(path: str | os.PathLike, overrides: Mapping[str, Any] | None = None) -> Study:
    """Read, parse and validate a study file.

    Parameters
    ----------
    path : path-like
        The ``.toml`` study file; relative input paths inside it are resolved
        against its directory.
    overrides : mapping, optional
        Dotted keys of tables and values that replace the file's, e.g.
        ``{"search.samples": 8, "maps.resolution": 21}`` (``codesign run --set``):
        a smaller run of the same study. They are validated like the file's own
        values; the study's :attr:`Study.source_text` is then the effective study
        (:func:`dumps`) under a comment naming the file and the overrides, so a
        results file records exactly what ran.

    Returns
    -------
    Study
        With :attr:`Study.path` and :attr:`Study.source_text` set.

    Raises
    ------
    StudyError
        The file is missing or unreadable, an override names no table key, or
        as :func:`loads`.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise StudyError(f"{p}: study file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise StudyError(f"{p}: cannot read the study file: {exc}") from None
    if not overrides:
        return _parse(text, str(p), p, p.resolve().parent)
    data = _toml(text, str(p))
    for key, value in overrides.items():
        *tables, leaf = str(key).split(".")
        node: Any = data
        for t in tables:
            if isinstance(node, list):  # an array of tables: its member called ``t``
                node = next((m for m in node if isinstance(m, dict) and m.get("name") == t), None)
                if node is None:
                    break
                continue
            top = node is data and t in _TOP_KEYS
            node = node.setdefault(t, {}) if top else node.get(t)
            if not isinstance(node, dict | list):
                break
        if not tables or not leaf or not isinstance(node, dict):
            raise StudyError(
                f"{p}: override {key!r} must be a dotted key into a table of the study, e.g. "
                "search.samples, or into a named member of an array of tables, e.g. "
                "family.box.count or object.apple_small.mass"
            )
        node[leaf] = value
    try:
        check_document(data)
    except InvalidStudyKey as exc:
        raise exc.located(f"{p} (with overrides)") from None
    built = _checked_build(data, text, p, p.resolve().parent, f"{p} (with overrides)")
    told = ", ".join(f"{k} = {_toml_value(v)}" for k, v in overrides.items())
    effective = f"# {p.name} with the overrides {told}\n" + dumps(built)
    return dataclasses.replace(built, source_text=effective)


def _toml(text: str, source: str) -> dict[str, Any]:
    """``tomllib.loads`` with the study's size, nesting and string limits (one-line errors)."""
    if len(text) > MAX_STUDY_BYTES:
        raise StudyError(
            f"{source}: a study file is at most {MAX_STUDY_BYTES} bytes, got {len(text)} characters"
        )
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise StudyError(f"{source}: invalid TOML: {exc}") from None
    except RecursionError:  # tomllib recurses per level of nesting
        raise StudyError(
            f"{source}: arrays and tables nest deeper than {MAX_NESTING} levels"
        ) from None
    try:
        check_document(data)
    except InvalidStudyKey as exc:
        raise exc.located(source) from None
    return data


def _checked_build(data: dict[str, Any], text: str, path: Path | None, base_dir: Path,
                   source: str) -> Study:  # fmt: skip
    """:func:`_build` with numpy's overflow, division and invalid operations as study errors.

    The values are bounded (:data:`MAX_MAGNITUDE`), so an arithmetic fault while the
    study's objects and gripper are built means values that do not fit together; the
    message names the file and the fault instead of printing numpy's warnings.
    """
    try:
        with np.errstate(over="raise", divide="raise", invalid="raise"):
            return _build(data, text, path, base_dir)
    except InvalidStudyKey as exc:
        raise exc.located(source) from None
    except (ArithmeticError, RecursionError) as exc:
        raise StudyError(
            f"{source}: the study's values overflow or vanish in floating point while it is "
            f"built ({type(exc).__name__}: {exc}); check the magnitudes and units (SI)"
        ) from None


def _parse(text: str, source: str, path: Path | None, base_dir: Path,
           topology_file: str | os.PathLike | None = None) -> Study:  # fmt: skip
    data = _toml(text, source)
    gripper = data.get("gripper")
    if topology_file is not None and isinstance(gripper, dict):
        named = gripper.get("topology")
        if isinstance(named, str) and _is_topology_path(named):
            gripper["topology"] = str(Path(topology_file).resolve())
    return _checked_build(data, text, path, base_dir, source)


def canonical(text: str, path: str | os.PathLike | None = None) -> str:
    """The effective study of a TOML text in canonical form (:func:`dumps`).

    Two texts of the same effective study — a file, or the same file with
    ``--set`` overrides of values it already has, or a results file's stored
    effective study — give the same canonical text, key by key.

    Parameters
    ----------
    text : str
        A study TOML text (a file's text or a stored effective study).
    path : path-like, optional
        The study file the text belongs to: its directory resolves relative
        paths and its stem is the default name.

    Returns
    -------
    str

    Raises
    ------
    StudyError
        If the text is not a valid study.
    """
    p = None if path is None else Path(path)
    base = Path.cwd() if p is None else p.resolve().parent
    return dumps(_parse(text, str(p) if p is not None else "<string>", p, base))


def _table_lines(header: str, spec: Any, skip: tuple[str, ...] = ()) -> list[str]:
    lines = ["", header]
    for f in dataclasses.fields(spec):
        value = getattr(spec, f.name)
        if f.init and f.name not in skip and value is not None:
            lines.append(f"{f.name} = {_toml_value(value)}")
    return lines


def dumps(study: Study) -> str:
    """The study in canonical TOML: every default written out, every dimension listed.

    ``loads(dumps(s)) == s`` for any valid study ``s`` (input paths are written
    absolute, so the text can be loaded from anywhere).

    Parameters
    ----------
    study : Study

    Returns
    -------
    str
        A TOML document.
    """
    lines = [f"name = {_toml_value(study.name)}"]
    if study.description:
        lines.append(f"description = {_toml_value(study.description)}")
    header = "[object]" if len(study.objects) == 1 else "[[object]]"
    for obj in study.objects:
        lines += _table_lines(header, obj)
    lines += _table_lines("[contact]", study.contact)
    g = study.gripper
    lines += _table_lines("[gripper]", g, skip=("options", "dimensions"))
    if g.options:
        lines += ["", "[gripper.options]"]
        lines += [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in g.options]
    for d in g.dimensions:
        lines += _table_lines(f"[gripper.dimensions.{_toml_key(d.name)}]", d, skip=("name",))
    for header, spec in (
        ("[control]", study.control),
        ("[loads]", study.loads),
        ("[search]", study.search),
    ):
        lines += _table_lines(header, spec)
    lines += ["", "[solver]"]
    lines += [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in study.solver.options]
    lines += _table_lines("[maps]", study.maps)
    lines += _table_lines("[output]", study.output)
    return "\n".join(lines) + "\n"
