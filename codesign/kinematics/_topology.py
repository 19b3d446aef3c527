"""Gripper topologies: :class:`Dimension`, :class:`Joint`, :class:`Link`, :class:`Pad`,
:class:`Chain` and :class:`Topology` (private; re-exported by :mod:`codesign.kinematics`).

Import convention::

    import codesign as cds
    from codesign.kinematics import Topology
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from codesign.errors import TopologyError

__all__ = [
    "JOINT_KINDS",
    "J_HAT",
    "Chain",
    "Dimension",
    "Joint",
    "Link",
    "Pad",
    "Topology",
    "default_skew",
]  # fmt: skip

#: The planar rotation by +90°, ``Ĵ = [[0, −1], [1, 0]]``.
J_HAT = np.array([[0.0, -1.0], [1.0, 0.0]])
J_HAT.flags.writeable = False

JOINT_KINDS = ("revolute", "prismatic")


# ---- validation helpers ----


def _number(owner: str, field: str, value: object, *, allow_inf: bool = False) -> float:
    """Return ``value`` as a float, or raise TopologyError naming ``owner.field``."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        raise TopologyError(f"{owner}: {field} must be a number, got {value!r}")
    out = float(value)
    if math.isnan(out) or (not allow_inf and math.isinf(out)):
        raise TopologyError(f"{owner}: {field} must be finite, got {value!r}")
    return out


def _value(owner: str, field: str, value: object) -> float | str:
    """A geometric value: a finite number, or the (non-empty) name of a Dimension."""
    if isinstance(value, str):
        if not value:
            raise TopologyError(f"{owner}: {field} must be a number or a dimension name, got ''")
        return value
    return _number(owner, field, value)


def _name(owner: str, field: str, value: object) -> str:
    if not isinstance(value, str):
        raise TopologyError(f"{owner}: {field} must be a str, got {value!r}")
    return value


def _tuple_of(owner: str, field: str, items: object, kind: type) -> tuple:
    """``items`` as a tuple whose entries are all ``kind``."""
    if isinstance(items, str | bytes) or not isinstance(items, Iterable):
        raise TopologyError(f"{owner}: {field} must be a sequence, got {items!r}")
    items = tuple(items)
    for i, item in enumerate(items):
        if not isinstance(item, kind):
            raise TopologyError(f"{owner}: {field}[{i}] must be a {kind.__name__}, got {item!r}")
    return items


def default_skew(n_joints: int) -> np.ndarray:
    """Default controller skew matrix: one ``Ĵ`` block per consecutive joint pair.

    Parameters
    ----------
    n_joints : int
        Number of gripper joints n_g.

    Returns
    -------
    numpy.ndarray
        ``(n_g, n_g)`` skew-symmetric matrix ``blkdiag(Ĵ, Ĵ, …)``, with a zero
        row and column for a leftover single joint when n_g is odd.
    """
    S = np.zeros((n_joints, n_joints))
    for i in range(0, n_joints - 1, 2):
        S[i : i + 2, i : i + 2] = J_HAT
    return S


# ---- descriptions ----


@dataclass(frozen=True)
class Dimension:
    """A design dimension: one entry of the vector ``dims``.

    Parameters
    ----------
    name : str
        Identifier, referenced by links, pads and chain bases.
    nominal : float
        Nominal value [unit].
    lower, upper : float
        Bounds [unit], ``lower <= nominal <= upper``.
    unit : str
        Unit of the value, ``"m"`` (default) or ``"rad"``.
    doc : str
        One line saying what the dimension is.
    """

    name: str
    nominal: float
    lower: float
    upper: float
    unit: str = "m"
    doc: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.isidentifier():
            raise TopologyError(f"Dimension: name must be an identifier, got {self.name!r}")
        owner = f"Dimension {self.name!r}"
        for field in ("nominal", "lower", "upper"):
            object.__setattr__(self, field, _number(owner, field, getattr(self, field)))
        if self.lower > self.upper:
            raise TopologyError(
                f"{owner}: lower must be <= upper, got lower={self.lower}, upper={self.upper}"
            )
        if not self.lower <= self.nominal <= self.upper:
            raise TopologyError(
                f"{owner}: nominal must lie in [lower, upper] = [{self.lower}, {self.upper}],"
                f" got {self.nominal}"
            )
        _name(owner, "unit", self.unit)
        _name(owner, "doc", self.doc)


@dataclass(frozen=True)
class Joint:
    """A joint of a serial chain.

    Parameters
    ----------
    kind : {"revolute", "prismatic"}
        Joint type.
    lower, upper : float
        Joint limits [rad] (revolute) or [m] (prismatic), ``lower <= upper``.
    torque_limit : float
        Actuator limit, > 0: torque [N·m] (revolute) or force [N] (prismatic);
        ``math.inf`` for an unlimited actuator.
    axis_angle : float
        Prismatic only: direction of travel relative to the current chain frame
        [rad]. Ignored for a revolute joint.
    offset : float
        Added to the joint variable: a revolute joint rotates the frame by
        ``q + offset`` [rad], a prismatic joint translates it by ``q + offset`` [m].
    name : str
        Optional label.
    """

    kind: str
    lower: float
    upper: float
    torque_limit: float
    axis_angle: float = 0.0
    offset: float = 0.0
    name: str = ""

    def __post_init__(self) -> None:
        owner = f"Joint {self.name!r}" if self.name else "Joint"
        _name(owner, "name", self.name)
        if self.kind not in JOINT_KINDS:
            raise TopologyError(f"{owner}: kind must be one of {JOINT_KINDS}, got {self.kind!r}")
        for field in ("lower", "upper", "axis_angle", "offset"):
            object.__setattr__(self, field, _number(owner, field, getattr(self, field)))
        tl = _number(owner, "torque_limit", self.torque_limit, allow_inf=True)
        object.__setattr__(self, "torque_limit", tl)
        if self.lower > self.upper:
            raise TopologyError(
                f"{owner}: joint limits reversed, lower={self.lower} > upper={self.upper}"
            )
        if tl <= 0.0:
            raise TopologyError(f"{owner}: torque_limit must be > 0 [N·m or N], got {tl}")


@dataclass(frozen=True)
class Link:
    """A uniform bar following a joint.

    Parameters
    ----------
    length : float or str
        Length [m] (> 0), or the name of a Dimension.
    linear_density : float
        Mass per length [kg/m], >= 0; mass = linear_density · length.
    name : str
        Optional label.
    """

    length: float | str
    linear_density: float
    name: str = ""

    def __post_init__(self) -> None:
        owner = f"Link {self.name!r}" if self.name else "Link"
        _name(owner, "name", self.name)
        length = _value(owner, "length", self.length)
        if isinstance(length, float) and length <= 0.0:
            raise TopologyError(f"{owner}: length must be > 0 [m], got {length}")
        object.__setattr__(self, "length", length)
        rho = _number(owner, "linear_density", self.linear_density)
        if rho < 0.0:
            raise TopologyError(f"{owner}: linear_density must be >= 0 [kg/m], got {rho}")
        object.__setattr__(self, "linear_density", rho)


@dataclass(frozen=True)
class Pad:
    """A circular contact pad fixed to a link (or to the chain's base).

    Parameters
    ----------
    link : int
        Index of the link in its chain, or -1 for the chain's (stationary) base.
    along : float or str
        Centre offset along the link from its start [m] (or a Dimension name).
    across : float or str
        Centre offset perpendicular to the link, positive to the left of the
        link direction [m] (or a Dimension name).
    radius : float or str
        Pad radius [m], > 0 (or a Dimension name).
    mass : float
        Pad mass [kg], >= 0: a point mass at the centre plus a disk inertia
        ½ m r².
    name : str
        Optional label.
    """

    link: int
    along: float | str
    across: float | str
    radius: float | str
    mass: float = 0.0
    name: str = ""

    def __post_init__(self) -> None:
        owner = f"Pad {self.name!r}" if self.name else "Pad"
        _name(owner, "name", self.name)
        if isinstance(self.link, bool) or not isinstance(self.link, int | np.integer):
            raise TopologyError(f"{owner}: link must be an int, got {self.link!r}")
        if self.link < -1:
            raise TopologyError(f"{owner}: link must be >= -1 (-1 = base), got {self.link}")
        object.__setattr__(self, "link", int(self.link))
        for field in ("along", "across", "radius"):
            object.__setattr__(self, field, _value(owner, field, getattr(self, field)))
        if isinstance(self.radius, float) and self.radius <= 0.0:
            raise TopologyError(f"{owner}: radius must be > 0 [m], got {self.radius}")
        mass = _number(owner, "mass", self.mass)
        if mass < 0.0:
            raise TopologyError(f"{owner}: mass must be >= 0 [kg], got {mass}")
        object.__setattr__(self, "mass", mass)


@dataclass(frozen=True)
class Chain:
    """A serial chain from a base pose: joint i is followed by link i.

    Parameters
    ----------
    name : str
        Chain label (unique within a topology).
    base_x, base_y : float or str
        Base position in the world [m] (or Dimension names).
    base_angle : float or str
        Base direction in the world [rad] (or a Dimension name).
    joints : sequence of Joint
        The chain's joints, in order (may be empty: a fixture).
    links : sequence of Link
        One link per joint.
    pads : sequence of Pad
        Pads fixed to this chain's links (``link`` indexes ``links``) or base.
    """

    name: str
    base_x: float | str
    base_y: float | str
    base_angle: float | str
    joints: tuple[Joint, ...]
    links: tuple[Link, ...]
    pads: tuple[Pad, ...]

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise TopologyError(f"Chain: name must be a non-empty str, got {self.name!r}")
        owner = f"Chain {self.name!r}"
        for field in ("base_x", "base_y", "base_angle"):
            object.__setattr__(self, field, _value(owner, field, getattr(self, field)))
        for field, kind in (("joints", Joint), ("links", Link), ("pads", Pad)):
            object.__setattr__(self, field, _tuple_of(owner, field, getattr(self, field), kind))
        if len(self.joints) != len(self.links):
            raise TopologyError(
                f"{owner}: needs one link per joint, got {len(self.joints)} joints and"
                f" {len(self.links)} links"
            )
        for i, pad in enumerate(self.pads):
            if pad.link >= len(self.links):
                raise TopologyError(
                    f"{owner}: pads[{i}].link = {pad.link} but the chain has"
                    f" {len(self.links)} links (valid: -1 … {len(self.links) - 1})"
                )


@dataclass(frozen=True, eq=False)
class Topology:
    """A gripper topology: chains, design dimensions and the controller's skew matrix.

    Parameters
    ----------
    name : str
        Topology label.
    chains : sequence of Chain
        The serial chains; the joint vector ``q_g`` and the pad list are the
        chains' joints and pads concatenated in this order.
    dimensions : sequence of Dimension
        Design dimensions; their order is the order of the vector ``dims``.
    S : array_like, optional
        ``(n_g, n_g)`` skew-symmetric matrix of the PD controller's
        anti-symmetric part (docs/theory/dynamics.rst). Default :func:`default_skew`.
    description : str
        Free text.
    q_nominal : array_like, optional
        Nominal joint configuration [rad or m] within the joint limits
        (plots, warm starts). Default: the middle of each joint's range.

    Raises
    ------
    TopologyError
        Unknown or duplicate dimension names, a length or pad radius whose
        dimension can be <= 0, an S that is not n_g × n_g skew-symmetric, a
        q_nominal outside the joint limits, or no pads at all.

    Notes
    -----
    Instances compare by identity (the dataclass holds numpy arrays).
    """

    name: str
    chains: tuple[Chain, ...]
    dimensions: tuple[Dimension, ...]
    S: np.ndarray | None = None
    description: str = ""
    q_nominal: np.ndarray | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise TopologyError(f"Topology: name must be a non-empty str, got {self.name!r}")
        owner = f"Topology {self.name!r}"
        _name(owner, "description", self.description)
        for field, kind in (("chains", Chain), ("dimensions", Dimension)):
            object.__setattr__(self, field, _tuple_of(owner, field, getattr(self, field), kind))
        if not self.chains:
            raise TopologyError(f"{owner}: needs at least one chain, got none")
        for what, names in (
            ("chain", [c.name for c in self.chains]),
            ("dimension", [d.name for d in self.dimensions]),
        ):
            if dup := sorted({n for n in names if names.count(n) > 1}):
                raise TopologyError(f"{owner}: duplicate {what} names {dup}")
        self._check_references()
        if not self.pads:
            raise TopologyError(f"{owner}: needs at least one pad, got none")
        n = self.n_joints
        S = default_skew(n) if self.S is None else np.array(self.S, dtype=float, copy=True)
        if S.shape != (n, n):
            raise TopologyError(f"{owner}: S must be {n}x{n} (n_g = {n}), got shape {S.shape}")
        if not np.all(np.isfinite(S)):
            raise TopologyError(f"{owner}: S must be finite, got {S.tolist()}")
        if np.max(np.abs(S + S.T), initial=0.0) > 1e-12 * max(1.0, np.max(np.abs(S), initial=0)):
            raise TopologyError(f"{owner}: S must be skew-symmetric (S = -S^T), got {S.tolist()}")
        S.flags.writeable = False
        object.__setattr__(self, "S", S)
        lo, hi = self.joint_lower, self.joint_upper
        if self.q_nominal is None:
            qn = 0.5 * (lo + hi)
        else:
            qn = np.array(self.q_nominal, dtype=float, copy=True).reshape(-1)
            if qn.shape != (n,):
                raise TopologyError(f"{owner}: q_nominal must have {n} entries, got {qn.size}")
            bad = ~((lo <= qn) & (qn <= hi))
            if np.any(bad):
                raise TopologyError(
                    f"{owner}: q_nominal {qn.tolist()} outside the joint limits"
                    f" [{lo.tolist()}, {hi.tolist()}]"
                )
        qn.flags.writeable = False
        object.__setattr__(self, "q_nominal", qn)

    def _check_references(self) -> None:
        """Every dimension name used exists; lengths and radii cannot reach <= 0."""
        owner = f"Topology {self.name!r}"
        dims = {d.name: d for d in self.dimensions}

        def check(where: str, value: float | str, positive: bool) -> None:
            if not isinstance(value, str):
                return
            if value not in dims:
                raise TopologyError(
                    f"{owner}: {where} refers to unknown dimension {value!r}; known: {sorted(dims)}"
                )
            if positive and dims[value].lower <= 0.0:
                raise TopologyError(
                    f"{owner}: {where} uses dimension {value!r} whose lower bound"
                    f" {dims[value].lower} is not > 0 [m]"
                )

        for c in self.chains:
            for field in ("base_x", "base_y", "base_angle"):
                check(f"chain {c.name!r} {field}", getattr(c, field), False)
            for i, link in enumerate(c.links):
                check(f"chain {c.name!r} links[{i}].length", link.length, True)
            for i, pad in enumerate(c.pads):
                check(f"chain {c.name!r} pads[{i}].along", pad.along, False)
                check(f"chain {c.name!r} pads[{i}].across", pad.across, False)
                check(f"chain {c.name!r} pads[{i}].radius", pad.radius, True)

    # ---- sizes and flattened views ----

    @property
    def joints(self) -> tuple[Joint, ...]:
        """All joints, chains concatenated (the order of ``q_g``)."""
        return tuple(j for c in self.chains for j in c.joints)

    @property
    def links(self) -> tuple[Link, ...]:
        """All links, chains concatenated (the columns of link_start etc.)."""
        return tuple(link for c in self.chains for link in c.links)

    @property
    def pads(self) -> tuple[Pad, ...]:
        """All pads, chains concatenated (the columns of pad_centres)."""
        return tuple(p for c in self.chains for p in c.pads)

    @property
    def n_joints(self) -> int:
        """Number of joints n_g."""
        return sum(len(c.joints) for c in self.chains)

    @property
    def n_pads(self) -> int:
        """Number of contact pads k."""
        return sum(len(c.pads) for c in self.chains)

    @property
    def n_dims(self) -> int:
        """Number of design dimensions."""
        return len(self.dimensions)

    @property
    def joint_lower(self) -> np.ndarray:
        """Lower joint limits [rad or m], shape (n_g,)."""
        return np.array([j.lower for j in self.joints], dtype=float)

    @property
    def joint_upper(self) -> np.ndarray:
        """Upper joint limits [rad or m], shape (n_g,)."""
        return np.array([j.upper for j in self.joints], dtype=float)

    @property
    def torque_limits(self) -> np.ndarray:
        """Actuator limits [N·m or N], shape (n_g,)."""
        return np.array([j.torque_limit for j in self.joints], dtype=float)

    @property
    def pad_names(self) -> tuple[str, ...]:
        """Pad labels; unnamed pads are called ``"<chain>.pad<i>"``."""
        return tuple(
            p.name or f"{c.name}.pad{i}" for c in self.chains for i, p in enumerate(c.pads)
        )

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Joint labels; unnamed joints are called ``"<chain>.joint<i>"``."""
        return tuple(
            j.name or f"{c.name}.joint{i}" for c in self.chains for i, j in enumerate(c.joints)
        )

    @property
    def dimension_names(self) -> tuple[str, ...]:
        """Dimension names, in the order of ``dims``."""
        return tuple(d.name for d in self.dimensions)

    @property
    def dimension_nominal(self) -> np.ndarray:
        """Nominal dimensions [m or rad], shape (n_dims,)."""
        return np.array([d.nominal for d in self.dimensions], dtype=float)

    @property
    def dimension_lower(self) -> np.ndarray:
        """Lower dimension bounds [m or rad], shape (n_dims,)."""
        return np.array([d.lower for d in self.dimensions], dtype=float)

    @property
    def dimension_upper(self) -> np.ndarray:
        """Upper dimension bounds [m or rad], shape (n_dims,)."""
        return np.array([d.upper for d in self.dimensions], dtype=float)

    def dimension_index(self, name: str) -> int:
        """Position of dimension ``name`` in ``dims``.

        Raises
        ------
        TopologyError
            If there is no such dimension.
        """
        for i, d in enumerate(self.dimensions):
            if d.name == name:
                return i
        raise TopologyError(
            f"Topology {self.name!r}: unknown dimension {name!r};"
            f" known: {list(self.dimension_names)}"
        )

    def dimension(self, name: str) -> Dimension:
        """The Dimension called ``name`` (TopologyError if unknown)."""
        return self.dimensions[self.dimension_index(name)]

    def dimension_vector(self, **overrides: float) -> np.ndarray:
        """Nominal dimension vector with some entries replaced.

        Parameters
        ----------
        **overrides : float
            ``name=value`` [m or rad] for dimensions to change.

        Returns
        -------
        numpy.ndarray
            Shape (n_dims,), in the order of ``dimensions``.

        Raises
        ------
        TopologyError
            For an unknown name or a non-finite value. Values outside the
            bounds are allowed (a study may probe them).
        """
        out = self.dimension_nominal
        for name, value in overrides.items():
            out[self.dimension_index(name)] = _number(f"Topology {self.name!r}", name, value)
        return out
