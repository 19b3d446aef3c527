"""Object families: ``[[family]]`` tables expanded into named objects (private).

A family is a base object and the ranges its members are drawn from: a size factor
(``scale``) applied to every in-plane length of the base, and absolute ranges of
single keys (``[family.vary]``). The draw is deterministic: one
:func:`numpy.random.default_rng` stream per family, seeded by ``seed``, read in a
fixed order, so the same study gives the same objects on every machine.

Import convention::

    import codesign as cds
    from codesign.study import FamilySpec
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from codesign.study._checks import InvalidStudyKey, _integer, _real, _text, _vector

__all__ = ["MAX_FAMILY", "FamilySpec"]

MAX_FAMILY = 1000
"""Most objects one family may expand to."""

LENGTH_KEYS = ("r", "a", "b", "corner_radius")
"""Scalar keys of an object that are in-plane lengths [m]: ``scale`` multiplies them
(and every point of ``vertices`` / ``points``)."""
VARY_KEYS = ("r", "a", "b", "p", "corner_radius", "mass", "density", "thickness",
             "pose_x", "pose_y", "pose_theta")  # fmt: skip
"""Keys ``[family.vary]`` may draw: the scalar object keys and the pose's components."""
_POSE = {"pose_x": 0, "pose_y": 1, "pose_theta": 2}
_UNITS = {"p": "-", "mass": "kg", "density": "kg/m³", "pose_theta": "rad"}


@dataclass(frozen=True)
class FamilySpec:
    """A family of objects: ``[[family]]`` (or one ``[family]``).

    The members are named ``<name>01``, ``<name>02``, … (zero-padded to the width
    of ``count``, at least two digits). Each member starts as a copy of ``base``;
    a size factor drawn uniformly from ``scale`` multiplies every in-plane length
    (:data:`LENGTH_KEYS`, ``vertices``, ``points``; not the pose) and a base
    ``mass`` by its square (the same material and thickness: mass follows the
    area; a ``density`` base needs nothing); then every key of ``vary`` is drawn
    uniformly from its ``[low, high]`` range and replaces the base value. Draws
    are made per member in the order: scale, then the ``vary`` keys
    alphabetically, from ``numpy.random.default_rng(seed)``.
    """

    name: str
    """Name prefix of the members (the family's label)."""
    count: int
    """Number of members, in [1, :data:`MAX_FAMILY`]."""
    base: Mapping[str, Any]
    """An ``[object]`` table without ``name``: the shape, its parameters, mass and pose."""
    seed: int = 0
    """Seed of the draws, an integer >= 0."""
    scale: tuple[float, float] | None = None
    """Range ``[low, high]`` of the size factor [-], 0 < low <= high; default none (1)."""
    vary: Mapping[str, Any] | None = None
    """``key = [low, high]`` per drawn key (:data:`VARY_KEYS`), in the key's unit
    ([m] for lengths and ``pose_x``, ``pose_y``; [rad] ``pose_theta``; [kg] ``mass``)."""

    def __post_init__(self) -> None:
        put = object.__setattr__
        k = "family"
        _text(f"{k}.name", self.name)
        if not self.name:
            raise InvalidStudyKey(f"{k}.name", self.name, "must not be empty")
        put(self, "count", _integer(f"{k}.count", self.count, 1, maximum=MAX_FAMILY))
        put(self, "seed", _integer(f"{k}.seed", self.seed, 0))
        if not isinstance(self.base, Mapping):
            raise InvalidStudyKey(f"{k}.base", self.base, "must be a table [family.base]")
        if "name" in self.base:
            raise InvalidStudyKey(f"{k}.base.name", self.base["name"],
                                  "members are named after family.name")  # fmt: skip
        put(self, "base", dict(self.base))
        if self.scale is not None:
            lo, hi = _vector(f"{k}.scale", self.scale, 2, "-")
            if not 0 < lo <= hi:
                raise InvalidStudyKey(
                    f"{k}.scale", self.scale, "must be [low, high], 0 < low <= high"
                )
            if "csv" in self.base:
                raise InvalidStudyKey(f"{k}.scale", self.scale, "cannot scale a contour read from "
                                      "csv: give the base's points instead")  # fmt: skip
            put(self, "scale", (lo, hi))
        vary = {} if self.vary is None else self.vary
        if not isinstance(vary, Mapping):
            raise InvalidStudyKey(f"{k}.vary", vary, "must be a table [family.vary]")
        ranges = {}
        for key in sorted(vary):
            if key not in VARY_KEYS:
                known = ", ".join(VARY_KEYS)
                raise InvalidStudyKey(f"{k}.vary.{key}", vary[key],
                                      f"unknown key (drawn keys: {known})")  # fmt: skip
            unit = _UNITS.get(key, "m")
            lo, hi = _vector(f"{k}.vary.{key}", vary[key], 2, unit)
            if not lo <= hi:
                raise InvalidStudyKey(f"{k}.vary.{key}", vary[key], f"must be [low, high] [{unit}]")
            ranges[key] = (lo, hi)
        put(self, "vary", ranges)

    @property
    def names(self) -> tuple[str, ...]:
        """The members' names, in order."""
        width = max(2, len(str(self.count)))
        return tuple(f"{self.name}{i:0{width}d}" for i in range(1, self.count + 1))

    def tables(self) -> tuple[dict[str, Any], ...]:
        """The members as ``[object]`` tables (named), in order."""
        rng = np.random.default_rng(self.seed)
        out = []
        for name in self.names:
            table = dict(self.base, name=name)
            if self.scale is not None:
                _scale(table, _draw(rng, self.scale))
            for key, span in self.vary.items():  # sorted: a fixed draw order
                value = _draw(rng, span)
                if key in _POSE:
                    pose = list(table.get("pose", (0.0, 0.0, 0.0)))
                    if len(pose) != 3:
                        raise InvalidStudyKey("family.base.pose", table.get("pose"),
                                              "must have 3 entries [m, m, rad]")  # fmt: skip
                    pose[_POSE[key]] = value
                    table["pose"] = pose
                else:
                    table[key] = value
            out.append(table)
        return tuple(out)


def _draw(rng: np.random.Generator, span: tuple[float, float]) -> float:
    """One uniform draw in ``[low, high]`` (``low`` exactly when the range is a point)."""
    lo, hi = span
    return float(lo + (hi - lo) * rng.random())


def _scale(table: dict[str, Any], s: float) -> None:
    """Multiply a member's in-plane lengths by ``s`` (and a given mass by ``s²``)."""
    for key in LENGTH_KEYS:
        if isinstance(table.get(key), int | float) and not isinstance(table[key], bool):
            table[key] = table[key] * s
    for key in ("vertices", "points"):
        if isinstance(table.get(key), list | tuple):
            table[key] = [[x * s for x in _pair(key, p)] for p in table[key]]
    if isinstance(table.get("mass"), int | float) and not isinstance(table["mass"], bool):
        table["mass"] = table["mass"] * s * s


def _pair(key: str, point: Any) -> tuple[float, float]:
    """A base point ``[x, y]`` [m] as numbers (the object's own check says more)."""
    if not isinstance(point, list | tuple) or len(point) != 2:
        raise InvalidStudyKey(f"family.base.{key}", point, "must be points [[x, y], ...] [m]")
    return tuple(_real(f"family.base.{key}", x, "m") for x in point)


def family_members(raw: Any) -> tuple[tuple[str, dict[str, Any]], ...]:
    """``(family key prefix, object table)`` of every member of ``[family]`` / ``[[family]]``."""
    if isinstance(raw, Mapping):
        entries = [("family", raw)]
    elif isinstance(raw, list) and raw:
        entries = [(f"family[{i}]", t) for i, t in enumerate(raw)]
    else:
        raise InvalidStudyKey(
            "family", None, "must be a table [family] or a non-empty array of tables [[family]]"
        )
    out = []
    for prefix, table in entries:
        if not isinstance(table, Mapping):
            raise InvalidStudyKey(prefix, None, "must be a table")
        unknown = [key for key in table if key not in _FAMILY_KEYS]
        if unknown:
            known = ", ".join(_FAMILY_KEYS)
            raise InvalidStudyKey(f"{prefix}.{unknown[0]}", None,
                                  f"unknown key (valid keys: {known})")  # fmt: skip
        for key in ("name", "count", "base"):
            if key not in table:
                raise InvalidStudyKey(f"{prefix}.{key}", None, "missing required key")
        try:
            family = FamilySpec(**table)
            members = family.tables()
        except InvalidStudyKey as exc:
            raise exc.located(None, "family", prefix) from None
        out += [(prefix, t) for t in members]
    return tuple(out)


_FAMILY_KEYS = ("name", "count", "base", "seed", "scale", "vary")
