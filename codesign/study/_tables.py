"""The physical study tables: objects, contact law, gripper and its dimensions (private).

Import convention::

    import codesign as cds
    from codesign.study import ContactSpec, GripperSpec, ObjectSpec
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
from collections.abc import Mapping
from dataclasses import InitVar, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

import gripper_topologies
from codesign.contact import ContactLaw, HertzCoulomb, HertzWalton, LinearSpring
from codesign.errors import CodesignError
from codesign.kinematics import Dimension, Topology
from codesign.objects import (
    Circle,
    Ellipse,
    MassProperties,
    Polygon,
    Shape,
    SplineShape,
    SuperEllipse,
)
from codesign.study._bounds import MAX_CELLS
from codesign.study._checks import (
    InvalidStudyKey,
    _choice,
    _integer,
    _label,
    _model_error,
    _nonnegative,
    _pairs,
    _points,
    _positive,
    _real,
    _suggest,
    _text,
    _vector,
)

__all__ = [
    "LAWS",
    "SHAPES",
    "ContactSpec",
    "DimensionSpec",
    "GripperSpec",
    "ObjectSpec",
]

SHAPES = ("circle", "ellipse", "superellipse", "polygon", "spline")
"""Values of ``object.shape``."""
LAWS = ("hertz-walton", "linear", "hertz-coulomb")
"""Values of ``contact.law``: :class:`HertzWalton`, :class:`LinearSpring`, :class:`HertzCoulomb`."""
_SHAPE_KEYS = {
    "circle": ("r",),
    "ellipse": ("a", "b"),
    "superellipse": ("a", "b", "p"),
    "polygon": ("vertices", "corner_radius"),
    "spline": ("points", "csv"),
}
_LAW_KEYS = {
    "hertz-walton": ("G", "nu", "pairing"),
    "hertz-coulomb": ("G", "nu", "pairing", "k_stick"),
    "linear": ("k_n", "k_t"),
}


# ---------------------------------------------------------------------------
# the tables
# ---------------------------------------------------------------------------


@dataclass(frozen=True, kw_only=True)
class ObjectSpec:
    """One object to grasp: ``[object]``, or one entry of ``[[object]]``.

    Give the parameters of the chosen ``shape`` only (circle: ``r``; ellipse:
    ``a, b``; superellipse: ``a, b, p``; polygon: ``vertices`` and optionally
    ``corner_radius``; spline: ``points`` or ``csv``) and exactly one of
    ``density`` (with ``thickness``) or ``mass``. The shape is given in its own
    frame; ``pose`` places that frame in the world.
    """

    name: str = "object"
    """Label of the object (unique in a study); ``[[object]]`` entries default to ``object<i>``."""
    shape: str
    """Boundary shape, one of :data:`SHAPES`."""
    r: float | None = None
    """Circle radius [m], > 0."""
    a: float | None = None
    """Ellipse / superellipse semi-axis along the shape's x [m], > 0."""
    b: float | None = None
    """Ellipse / superellipse semi-axis along the shape's y [m], > 0."""
    p: float | None = None
    """Superellipse exponent [-], in [0.05, 500] (2 = ellipse)."""
    vertices: tuple[tuple[float, float], ...] | None = None
    """Polygon vertices ``[[x, y], ...]`` [m], either orientation, at least 3."""
    corner_radius: float | None = None
    """Polygon corner rounding radius [m], >= 0; default 0 (sharp) for a polygon."""
    points: tuple[tuple[float, float], ...] | None = None
    """Spline contour points ``[[x, y], ...]`` [m], at least 3 (or give ``csv``)."""
    csv: Path | None = None
    """Spline contour CSV file (two columns x, y [m]), relative to the study file."""
    pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """Pose ``[x, y, theta]`` of the shape frame in the world [m, m, rad]."""
    density: float | None = None
    """Mass density [kg/m³], > 0 (with ``thickness``); or give ``mass``."""
    mass: float | None = None
    """Mass [kg], > 0; or give ``density`` and ``thickness``."""
    thickness: float | None = None
    """Extent normal to the plane [m], > 0; required with ``density``."""

    def __post_init__(self) -> None:
        k = "object"
        put = object.__setattr__
        _label(f"{k}.name", self.name)
        _choice(f"{k}.shape", self.shape, SHAPES)
        own = _SHAPE_KEYS[self.shape]
        for other in ("r", "a", "b", "p", "vertices", "corner_radius", "points", "csv"):
            if other not in own and getattr(self, other) is not None:
                raise InvalidStudyKey(
                    f"{k}.{other}",
                    getattr(self, other),
                    f"does not apply to shape {self.shape!r} (its parameters: {', '.join(own)})",
                )
        required = {"circle": ("r",), "ellipse": ("a", "b"), "superellipse": ("a", "b", "p")}
        required["polygon"] = ("vertices",)
        for name in required.get(self.shape, ()):
            if getattr(self, name) is None:
                raise InvalidStudyKey(
                    f"{k}.{name}", None, f"missing; shape {self.shape!r} needs it"
                )
        for name in ("r", "a", "b"):
            if getattr(self, name) is not None:
                put(self, name, _positive(f"{k}.{name}", getattr(self, name), "m"))
        if self.p is not None:
            rule = "superellipse exponent must be in [0.05, 500]"
            put(self, "p", _real(f"{k}.p", self.p, "-", lambda x: 0.05 <= x <= 500, rule))
        if self.shape == "polygon":
            put(self, "vertices", _points(f"{k}.vertices", self.vertices))
            radius = 0.0 if self.corner_radius is None else self.corner_radius
            put(self, "corner_radius", _nonnegative(f"{k}.corner_radius", radius, "m"))
        if self.shape == "spline":
            if (self.points is None) == (self.csv is None):
                raise InvalidStudyKey(
                    f"{k}.points", self.points, "a spline needs exactly one of points or csv"
                )
            if self.points is not None:
                put(self, "points", _points(f"{k}.points", self.points))
            else:
                if not isinstance(self.csv, str | os.PathLike):
                    raise InvalidStudyKey(f"{k}.csv", self.csv, "must be a file path (a string)")
                put(self, "csv", Path(self.csv))
        put(self, "pose", _vector(f"{k}.pose", self.pose, 3, "m, m, rad"))
        if self.density is not None and self.mass is not None:
            raise InvalidStudyKey(f"{k}.mass", self.mass, "give either density or mass, not both")
        if self.density is None and self.mass is None:
            raise InvalidStudyKey(
                f"{k}.density", None, "missing; give density [kg/m³] (with thickness) or mass [kg]"
            )
        for name, unit in (("density", "kg/m³"), ("mass", "kg"), ("thickness", "m")):
            if getattr(self, name) is not None:
                put(self, name, _positive(f"{k}.{name}", getattr(self, name), unit))
        if self.density is not None and self.thickness is None:
            raise InvalidStudyKey(f"{k}.thickness", None, "missing; density needs a thickness [m]")
        self.mass_properties()  # builds the shape: self-intersections, CSV errors, ...

    def build_shape(self) -> Shape:
        """The :mod:`codesign.objects` shape (in its own frame).

        Returns
        -------
        Shape
            :class:`Circle`, :class:`Ellipse`, :class:`SuperEllipse`,
            :class:`Polygon` or :class:`SplineShape`.

        Raises
        ------
        InvalidStudyKey
            If the shape rejects its parameters (e.g. self-intersecting vertices,
            an unreadable CSV file).
        """
        keys = ("r", "a", "b", "p", "vertices", "corner_radius", "points")
        try:
            if self.shape == "circle":
                return Circle(self.r)
            if self.shape == "ellipse":
                return Ellipse(self.a, self.b)
            if self.shape == "superellipse":
                return SuperEllipse(self.a, self.b, self.p)
            if self.shape == "polygon":
                return Polygon(np.array(self.vertices), self.corner_radius)
            if self.points is not None:
                return SplineShape.from_points(np.array(self.points))
            return SplineShape.from_csv(self.csv)
        except CodesignError as exc:
            default = "object.csv" if self.csv is not None else "object.shape"
            raise _model_error(default, exc, keys, "object") from None

    def mass_properties(self) -> MassProperties:
        """Mass [kg], centroid (shape frame) [m] and central inertia [kg·m²] of the object.

        With ``mass`` given, the density is ``mass / area`` on a unit thickness
        (the inertia of a uniform prism does not depend on its thickness).
        """
        shape = self.build_shape()
        if self.density is not None:
            return shape.mass_properties(self.density, self.thickness)
        return shape.mass_properties(self.mass / shape.area, 1.0)


@dataclass(frozen=True, kw_only=True)
class ContactSpec:
    """The contact law, shared by every contact: ``[contact]``.

    ``law = "hertz-walton"`` and ``"hertz-coulomb"`` need ``G`` and ``nu``
    (optionally ``pairing``; ``hertz-coulomb`` also ``k_stick``); ``"linear"``
    needs ``k_n`` and ``k_t``. Keys of another law are rejected.
    """

    law: str = "hertz-walton"
    """Contact law, one of :data:`LAWS`."""
    G: float | None = None
    """Shear modulus [Pa], > 0 (Hertz laws)."""
    nu: float | None = None
    """Poisson ratio [-], in (-1, 0.5] (Hertz laws)."""
    mu: float
    """Coulomb friction coefficient [-], > 0."""
    k_n: float | None = None
    """Normal stiffness [N/m], > 0 (linear law)."""
    k_t: float | None = None
    """Tangential stiffness [N/m], > 0 (linear law)."""
    k_stick: float | None = None
    """Tangential stick stiffness [N/m], > 0 (hertz-coulomb; default 1e6)."""
    b_n: float = 0.0
    """Normal damping [N·s/m] (``damping = "scaled"``: [N·s/m²]), >= 0."""
    b_t: float = 0.0
    """Tangential damping [N·s/m] (``damping = "scaled"``: [N·s/m²]), >= 0."""
    damping: str = "linear"
    """Damping weight: ``"linear"`` (w = 1) or ``"scaled"`` by the penetration (see the
    multi-contact paper)."""
    pairing: str | None = None
    """Hertz constants: ``"elastic-rigid"`` (the papers', default) or ``"identical"`` (halved)."""
    f_min: float
    """Smallest normal force of every contact [N], > 0 (keeps the contacts closed)."""
    f_max: float
    """Largest contact force magnitude ``|F_i|`` [N], >= f_min."""
    friction_margin: float = 0.9
    """Usable fraction of the friction cone, ``|f_t| <= margin·μ f_n`` [-], in (0, 1]."""

    def __post_init__(self) -> None:
        k, put = "contact", object.__setattr__
        _choice(f"{k}.law", self.law, LAWS)
        own = _LAW_KEYS[self.law]
        for other in ("G", "nu", "k_n", "k_t", "k_stick", "pairing"):
            if other not in own and getattr(self, other) is not None:
                raise InvalidStudyKey(
                    f"{k}.{other}",
                    getattr(self, other),
                    f"does not apply to law {self.law!r} (its parameters: {', '.join(own)})",
                )
        needed = ("k_n", "k_t") if self.law == "linear" else ("G", "nu")
        for name in needed:
            if getattr(self, name) is None:
                raise InvalidStudyKey(f"{k}.{name}", None, f"missing; law {self.law!r} needs it")
        if self.law != "linear":
            put(self, "G", _positive(f"{k}.G", self.G, "Pa", "shear modulus must"))
            rule = "Poisson ratio must be in (-1, 0.5]"
            put(self, "nu", _real(f"{k}.nu", self.nu, "-", lambda x: -1 < x <= 0.5, rule))
            pairing = "elastic-rigid" if self.pairing is None else self.pairing
            put(self, "pairing", _choice(f"{k}.pairing", pairing, ("elastic-rigid", "identical")))
        else:
            put(self, "k_n", _positive(f"{k}.k_n", self.k_n, "N/m"))
            put(self, "k_t", _positive(f"{k}.k_t", self.k_t, "N/m"))
        if self.law == "hertz-coulomb":
            stick = 1.0e6 if self.k_stick is None else self.k_stick
            put(self, "k_stick", _positive(f"{k}.k_stick", stick, "N/m"))
        put(self, "mu", _positive(f"{k}.mu", self.mu, "-", "friction coefficient must"))
        put(self, "b_n", _nonnegative(f"{k}.b_n", self.b_n, "N·s/m", "damping must"))
        put(self, "b_t", _nonnegative(f"{k}.b_t", self.b_t, "N·s/m", "damping must"))
        _choice(f"{k}.damping", self.damping, ("linear", "scaled"))
        put(self, "f_min", _positive(f"{k}.f_min", self.f_min, "N"))
        put(self, "f_max", _positive(f"{k}.f_max", self.f_max, "N"))
        if self.f_min > self.f_max:
            raise InvalidStudyKey(f"{k}.f_min", self.f_min, f"must be <= f_max = {self.f_max} [N]")
        rule = "friction margin must be in (0, 1]"
        margin = _real(
            f"{k}.friction_margin", self.friction_margin, "-", lambda x: 0 < x <= 1, rule
        )
        put(self, "friction_margin", margin)
        self.build_law()

    def build_law(self) -> ContactLaw:
        """The :mod:`codesign.contact` law: HertzWalton, LinearSpring or HertzCoulomb."""
        common = {"mu": self.mu, "b_n": self.b_n, "b_t": self.b_t, "damping": self.damping}
        try:
            if self.law == "linear":
                return LinearSpring(k_n=self.k_n, k_t=self.k_t, **common)
            hertz = {"G": self.G, "nu": self.nu, "pairing": self.pairing, **common}
            if self.law == "hertz-coulomb":
                return HertzCoulomb(k_stick=self.k_stick, **hertz)
            return HertzWalton(**hertz)
        except CodesignError as exc:
            keys = ("G", "nu", "mu", "k_n", "k_t", "k_stick", "b_n", "b_t", "damping", "pairing")
            raise _model_error("contact.law", exc, keys, "contact") from None


@dataclass(frozen=True, kw_only=True)
class DimensionSpec:
    """Bounds and grid of one design dimension: ``[gripper.dimensions.<name>]``.

    ``lower = upper`` fixes the dimension (see also ``[gripper.fixed]``).
    """

    name: str
    """Dimension name; must be one of the topology's ``dimension_names``."""
    lower: float
    """Lower bound [m, or rad for angles]."""
    upper: float
    """Upper bound [m, or rad], >= lower."""
    cells: int = 1
    """Grid cells along this dimension for Algorithm 6.1 (1 = not gridded), in [1, 10000]; 1 if
    fixed. The product over the dimensions counts in the work bound (``search.samples``)."""
    nominal: float | None = None
    """Nominal value / initial guess [m or rad] in [lower, upper]; default: the topology's,
    clipped to the bounds."""

    def __post_init__(self) -> None:
        k = f"gripper.dimensions.{self.name}"
        _text(k, self.name)
        put = object.__setattr__
        put(self, "lower", _real(f"{k}.lower", self.lower, "m or rad"))
        put(self, "upper", _real(f"{k}.upper", self.upper, "m or rad"))
        if self.lower > self.upper:
            raise InvalidStudyKey(
                f"{k}.lower", self.lower, f"must be <= upper = {self.upper} [m or rad]"
            )
        put(self, "cells", _integer(f"{k}.cells", self.cells, 1, maximum=MAX_CELLS))
        if self.fixed and self.cells != 1:
            raise InvalidStudyKey(f"{k}.cells", self.cells, "a fixed dimension has 1 cell")
        if self.nominal is not None:
            rule = f"must lie in [lower, upper] = [{self.lower}, {self.upper}]"
            ok = lambda x: self.lower <= x <= self.upper  # noqa: E731
            put(self, "nominal", _real(f"{k}.nominal", self.nominal, "m or rad", ok, rule))

    @property
    def fixed(self) -> bool:
        """True if ``lower == upper``."""
        return self.lower == self.upper

    @property
    def edges(self) -> tuple[float, ...]:
        """The ``cells + 1`` cell edges from lower to upper, equally spaced [m or rad]."""
        return tuple(np.linspace(self.lower, self.upper, self.cells + 1).tolist())


def _is_topology_path(name: str) -> bool:
    return gripper_topologies.is_path(name)


@dataclass(frozen=True, kw_only=True)
class GripperSpec:
    """The gripper: ``[gripper]``, its ``options``, ``dimensions.<name>`` and ``fixed`` tables.

    Dimensions are resolved against the topology on creation: each of the
    topology's dimensions appears in :attr:`dimensions`, in the topology's order,
    with the bounds from ``[gripper.dimensions.<name>]``, or ``value`` for both
    bounds from ``[gripper.fixed] <name> = value``, or else — ``unlisted =
    "free"`` (default) — the topology's own bounds, or — ``unlisted =
    "nominal"`` — fixed at the topology's nominal value. :attr:`model` is the
    topology with these bounds and the joint/torque overrides applied.
    """

    topology: str
    """A name from ``gripper_topologies.available()`` or a path to a ``.py`` module defining
    ``build(**options)``, relative to the study file (absolute after loading). A module is
    Python code that loading the study runs: first in a child process
    (:func:`gripper_topologies.probe`, so that a module that raises, exits or crashes is one
    error), then in this one."""
    options: tuple[tuple[str, Any], ...] = ()
    """Keyword options of the topology's ``build`` (``[gripper.options]``), sorted by name."""
    dimensions: tuple[DimensionSpec, ...] = ()
    """Dimension bounds and grid; resolved to all of the topology's dimensions, in its order."""
    clearance: float = 0.01
    """Smallest distance between links and the object [m], >= 0."""
    placement: tuple[str, ...] = ()
    """Dimensions that place the gripper rather than shape it (e.g. ``["palm_y"]``): with
    several objects the refinement lets each object have its own value (the robot positions
    the gripper for each), within the cell's bounds; the other dimensions are shared."""
    torque_limits: tuple[float, ...] | None = None
    """Actuator limits per joint [N·m or N], > 0 (inf allowed); default the topology's."""
    joint_lower: tuple[float, ...] | None = None
    """Lower joint limits [rad or m]; default the topology's."""
    joint_upper: tuple[float, ...] | None = None
    """Upper joint limits [rad or m]; default the topology's."""
    fixed: InitVar[Mapping[str, float] | None] = None
    """``[gripper.fixed]``: ``name = value`` [m or rad] fixes a dimension (lower = upper)."""
    unlisted: InitVar[str] = "free"
    """Dimensions listed nowhere: ``"free"`` (topology bounds) or ``"nominal"`` (fixed)."""
    model: Topology = field(init=False, compare=False, repr=False)
    """The effective topology (bounds and limits of this spec applied)."""

    def __post_init__(self, fixed: Mapping[str, float] | None, unlisted: str) -> None:
        k, put = "gripper", object.__setattr__
        _text(f"{k}.topology", self.topology)
        if _is_topology_path(self.topology):
            put(self, "topology", str(Path(self.topology).resolve()))
        elif self.topology not in (names := gripper_topologies.available()):
            raise InvalidStudyKey(
                f"{k}.topology",
                self.topology,
                f"unknown topology{_suggest(self.topology, names)} (available: {', '.join(names)};"
                " or give a path to a .py module)",
            )
        options = _pairs(f"{k}.options", self.options)
        for name, value in options.items():
            items = value if isinstance(value, list | tuple) else [value]
            if not all(isinstance(x, bool | int | float | str) for x in items):
                raise InvalidStudyKey(
                    f"{k}.options.{name}", value, "must be a number, string, boolean or array"
                )
        put(self, "options", tuple(sorted(options.items())))
        base = self._load(options)
        put(self, "clearance", _nonnegative(f"{k}.clearance", self.clearance, "m"))
        put(self, "dimensions", self._resolve(base, fixed, unlisted))
        place = self.placement
        if isinstance(place, str) or not isinstance(place, list | tuple):
            raise InvalidStudyKey(f"{k}.placement", place, "must be an array of dimension names")
        for i, name in enumerate(place):
            if name not in base.dimension_names:
                raise InvalidStudyKey(
                    f"{k}.placement[{i}]", name, f"not a dimension of {base.name!r}"
                    f"{_suggest(str(name), base.dimension_names)} "
                    f"(dimensions: {', '.join(base.dimension_names)})",
                )  # fmt: skip
        put(self, "placement", tuple(place))
        n = base.n_joints
        for name, default, unit in (
            ("torque_limits", base.torque_limits, "N·m or N"),
            ("joint_lower", base.joint_lower, "rad or m"),
            ("joint_upper", base.joint_upper, "rad or m"),
        ):
            value = getattr(self, name)
            if value is None:
                value = tuple(default.tolist())
            torque = name == "torque_limits"
            vec = _vector(f"{k}.{name}", value, n, f"{unit}; one per joint, n_g = {n}", torque)
            if torque:
                for i, x in enumerate(vec):
                    _positive(f"{k}.{name}[{i}]", x, unit, "actuator limits must", allow_inf=True)
            put(self, name, vec)
        for i, (lo, hi) in enumerate(zip(self.joint_lower, self.joint_upper, strict=True)):
            if lo > hi:
                raise InvalidStudyKey(
                    f"{k}.joint_lower[{i}]", lo, f"must be <= joint_upper[{i}] = {hi} [rad or m]"
                )
        put(self, "model", self._apply(base))

    def _load(self, options: dict[str, Any]) -> Topology:
        try:
            if _is_topology_path(self.topology):  # user code: try it in a child process first
                gripper_topologies.probe(self.topology, **options)
            return gripper_topologies.load(self.topology, **options)
        except (CodesignError, ValueError, TypeError) as exc:  # build() is user code
            module = ("does not exist", "import", "does not define", "must return")
            key = "gripper.options" if options else "gripper.topology"
            if "does not accept" not in str(exc) and (
                _is_topology_path(self.topology) or any(s in str(exc) for s in module)
            ):
                key = "gripper.topology"
            raise InvalidStudyKey(key, None, f"{type(exc).__name__}: {exc}") from None

    def _resolve(self, base: Topology, fixed: Any, unlisted: str) -> tuple[DimensionSpec, ...]:
        names = base.dimension_names
        given: dict[str, DimensionSpec] = {}
        for spec in self.dimensions:
            if not isinstance(spec, DimensionSpec):
                raise InvalidStudyKey("gripper.dimensions", spec, "must be DimensionSpec entries")
            key = f"gripper.dimensions.{spec.name}"
            if spec.name not in names:
                raise InvalidStudyKey(
                    key,
                    None,
                    f"unknown dimension of topology {base.name!r}{_suggest(spec.name, names)}"
                    f" (dimensions: {', '.join(names)})",
                )
            if spec.name in given:
                raise InvalidStudyKey(key, None, "listed twice")
            given[spec.name] = spec
        for name, value in _pairs("gripper.fixed", fixed or {}).items():
            key = f"gripper.fixed.{name}"
            if name not in names:
                raise InvalidStudyKey(
                    key,
                    value,
                    f"unknown dimension of topology {base.name!r}{_suggest(name, names)}",
                )
            if name in given:
                raise InvalidStudyKey(key, value, f"also given as [gripper.dimensions.{name}]")
            x = _real(key, value, base.dimension(name).unit)
            given[name] = DimensionSpec(name=name, lower=x, upper=x, nominal=x)
        _choice("gripper.unlisted", unlisted, ("free", "nominal"))
        out = []
        for d in base.dimensions:
            spec = given.get(d.name)
            if spec is None:
                lo, hi = (d.lower, d.upper) if unlisted == "free" else (d.nominal, d.nominal)
                spec = DimensionSpec(name=d.name, lower=lo, upper=hi)
            if spec.nominal is None:
                nominal = min(max(d.nominal, spec.lower), spec.upper)
                spec = dataclasses.replace(spec, nominal=nominal)
            out.append(spec)
        return tuple(out)

    def _apply(self, base: Topology) -> Topology:
        dims = tuple(
            Dimension(s.name, s.nominal, s.lower, s.upper, d.unit, d.doc)
            for s, d in zip(self.dimensions, base.dimensions, strict=True)
        )
        chains, j = [], 0
        for chain in base.chains:
            joints = []
            for joint in chain.joints:
                joints.append(
                    dataclasses.replace(
                        joint,
                        lower=self.joint_lower[j],
                        upper=self.joint_upper[j],
                        torque_limit=self.torque_limits[j],
                    )
                )
                j += 1
            chains.append(dataclasses.replace(chain, joints=tuple(joints)))
        q = np.clip(base.q_nominal, self.joint_lower, self.joint_upper)
        try:
            return dataclasses.replace(base, chains=tuple(chains), dimensions=dims, q_nominal=q)
        except CodesignError as exc:
            match = re.search(r"dimension '(\w+)'", str(exc))
            key = f"gripper.dimensions.{match.group(1)}.lower" if match else "gripper.dimensions"
            raise InvalidStudyKey(key, None, str(exc)) from None

    @property
    def free_dimensions(self) -> tuple[str, ...]:
        """Names of the dimensions with ``lower < upper`` (design variables)."""
        return tuple(d.name for d in self.dimensions if not d.fixed)

    @property
    def n_cells(self) -> int:
        """Number of dimension-grid cells, the product of ``cells``."""
        return math.prod(d.cells for d in self.dimensions)

    def dimension(self, name: str) -> DimensionSpec:
        """The resolved :class:`DimensionSpec` called ``name`` (KeyError if unknown)."""
        for d in self.dimensions:
            if d.name == name:
                return d
        raise KeyError(name)
