"""Stability-region maps: the criterion and the exact decay rate over the gain space.

MODEL.md §9 (seed 000 §7, Figure 2). The PD gains enter the linearised grasp
affinely and only in the gripper block,

.. math::

    K_p(g) = K_p(0) + \\mathrm{blkdiag}(0_3, K_{p,c}(g)), \\qquad
    K_d(g) = K_d(0) + \\mathrm{blkdiag}(0_3, K_{d,c}(g)),

while ``D`` does not depend on them. So the grasp is linearised **once** (at zero
gains, :func:`affine_gains`), and the matrices of a whole grid are built by numpy
broadcasting and handed to the batched :func:`codesign.stability.criterion` and
:func:`codesign.stability.decay_rate` — no Python loop over grid points. A
quantity that does not depend on an axis keeps a length-1 axis there: in the
(kpas, kdas) section α and β are computed once, γ per column and δ per row;
only the eigenvalues need every grid point.

What this module makes:

- :func:`gain_section`: a 2-D cross-section through the design's gains
  (:class:`GainMap`, Figure-2 style), with the design's distances to the edges of
  the certified and the exactly stable regions (:class:`Robustness`);
- :func:`gain_grid`: the same on an N-D grid (all gains by default);
- :func:`sweep`: one gain swept, margin and decay rate (:class:`GainSweep`);
- :func:`robustness`: edge distances along one gain from a fine 1-D sweep (not a
  bisection: the exact boundary is not monotone, MODEL.md §6);
- :func:`stable_arcs` and :func:`stable_regions`: contiguous feasible *regions*
  of a periodic 1-D or 2-D mask over contact positions (seed 004), not isolated
  points.

Every gain map evaluates, per grid point, the criterion margin ``m``, whether
it certifies, ``α, β, γ, δ`` and the exact decay rate ``σ = −max Re λ(A)``.

Import convention::

    import codesign as cds
    from codesign.maps import gain_section

    gmap = gain_section(model, point, axes=("kpas", "kdas"), resolution=101)
    gmap.certified.mean(), gmap.robustness[0].certified.down
"""

from __future__ import annotations

import math
import types
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import scipy.ndimage

from codesign.stability import criterion, decay_rate

__all__ = [
    "AffineGains",
    "Arc",
    "ArrayBundle",
    "EdgeDistance",
    "GainMap",
    "GainSweep",
    "NamedArray",
    "Region",
    "RegionMap",
    "Robustness",
    "affine_gains",
    "auto_range",
    "gain_grid",
    "gain_section",
    "gain_units",
    "is_antisymmetric",
    "robustness",
    "stable_arcs",
    "stable_regions",
    "sweep",
]

_CHUNK_POINTS = 20000
"""Grid points per batched evaluation (bounds the memory of the stacked matrices)."""

_MAX_POINTS = 5_000_000
"""Largest grid :func:`gain_grid` accepts."""

_VALUE_UNITS = {
    "margin": "-",
    "certified": "-",
    "decay_rate": "1/s",
    "alpha": "1/s^2",
    "beta": "1/s",
    "gamma": "1/s^2",
    "delta": "1/s",
}
_FIELDS = tuple(_VALUE_UNITS)
_J = np.array([[0.0, -1.0], [1.0, 0.0]])  # Ĵ


# ---------------------------------------------------------------------------
# gains: names, units, the affine structure
# ---------------------------------------------------------------------------


def is_antisymmetric(name: str) -> bool:
    """True for a gain of a skew (anti-symmetric) part: its name contains ``"as"``.

    ``kpas``, ``kdas`` (scalar structure) and ``kp_as_01``, ``kd_as_01`` (full)
    are; ``kps``, ``kds``, ``kp_0``, ``kp_s_00`` are not.
    """
    return "as" in name


def _is_derivative(name: str) -> bool:
    return name.startswith("kd")


def gain_units(model) -> tuple[str, ...]:
    """Units of the controller gains of ``model``, in the order of its gains vector.

    Proportional gains are ``"N*m/rad"`` (revolute joints) or ``"N/m"``
    (prismatic), derivative gains ``"N*m*s/rad"`` or ``"N*s/m"``. An entry that
    couples a revolute and a prismatic joint (``full`` structure) is ``"N"`` or
    ``"N*s"``; a scalar gain over joints of both kinds is ``"SI (mixed joints)"``.

    Parameters
    ----------
    model : codesign.model.GraspModel

    Returns
    -------
    tuple of str
    """
    kinds = [j.kind for j in model.topology.joints]
    ctrl = model.controller

    def unit(name: str, joints: Sequence[int]) -> str:
        d = _is_derivative(name)
        used = {kinds[j] for j in joints}
        if used == {"revolute"}:
            return "N*m*s/rad" if d else "N*m/rad"
        if used == {"prismatic"}:
            return "N*s/m" if d else "N/m"
        if len(joints) == 2:
            return "N*s" if d else "N"
        return "SI (mixed joints)"

    out = []
    for name in ctrl.gain_names:
        if ctrl.structure == "scalar":
            out.append(unit(name, range(len(kinds))))
        elif ctrl.structure == "diagonal":
            out.append(unit(name, [int(name.rsplit("_", 1)[1])]))
        else:
            ij = name.rsplit("_", 1)[1]
            out.append(unit(name, [int(ij[0]), int(ij[1])]))
    return tuple(out)


def _frozen_array(owner: str, name: str, value: Any, shape: tuple | None = None) -> np.ndarray:
    arr = np.array(value, dtype=float)
    if shape is not None and arr.shape != shape:
        raise ValueError(f"{owner}: {name} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{owner}: {name} must be finite")
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True, eq=False)
class AffineGains:
    """The linearised grasp as an affine function of the controller gains.

    ``Kp(g) = Kp0 + Σ_j g_j Kp_basis[j]`` and ``Kd(g) = Kd0 + Σ_j g_j Kd_basis[j]``;
    ``D`` is constant. Build it from a model with :func:`affine_gains`, or directly
    for a hand-made system (any ``n``; the basis need not be confined to a block).

    Parameters
    ----------
    D : ndarray, shape (n, n)
        Mass matrix [kg, kg·m², …], symmetric positive definite.
    Kp0, Kd0 : ndarray, shape (n, n)
        Stiffness [N/m, N·m/rad, …] and damping [N·s/m, N·m·s/rad, …] at zero gains.
    Kp_basis, Kd_basis : ndarray, shape (n_gains, n, n)
        Change of Kp and Kd per unit of each gain.
    gain_names : tuple of str
        Names of the gains, e.g. ``("kps", "kpas", "kds", "kdas")``.
    gains : ndarray, shape (n_gains,)
        The design's gains: the point the maps go through.
    gain_units : tuple of str, optional
        Unit of each gain (default ``"-"``).
    label : str, optional
        Free text (e.g. the topology name).
    residual : float, optional
        ``max |Q(q*, 0)|`` of the linearisation point [N, N·m]: 0 at an equilibrium.
    """

    D: np.ndarray
    Kp0: np.ndarray
    Kd0: np.ndarray
    Kp_basis: np.ndarray
    Kd_basis: np.ndarray
    gain_names: tuple[str, ...]
    gains: np.ndarray
    gain_units: tuple[str, ...] = ()
    label: str = ""
    residual: float = 0.0

    def __post_init__(self) -> None:
        owner = "AffineGains"
        D = np.asarray(self.D, dtype=float)
        if D.ndim != 2 or D.shape[0] != D.shape[1] or D.shape[0] == 0:
            raise ValueError(f"{owner}: D must be a square (n, n) matrix, got shape {D.shape}")
        n = D.shape[0]
        names = tuple(str(g) for g in self.gain_names)
        m = len(names)
        if len(set(names)) != m:
            raise ValueError(f"{owner}: gain_names must be unique, got {names}")
        object.__setattr__(self, "gain_names", names)
        object.__setattr__(self, "D", _frozen_array(owner, "D", D, (n, n)))
        for name in ("Kp0", "Kd0"):
            object.__setattr__(self, name, _frozen_array(owner, name, getattr(self, name), (n, n)))
        for name in ("Kp_basis", "Kd_basis"):
            value = _frozen_array(owner, name, getattr(self, name), (m, n, n))
            object.__setattr__(self, name, value)
        object.__setattr__(self, "gains", _frozen_array(owner, "gains", self.gains, (m,)))
        units = tuple(self.gain_units) if self.gain_units else ("-",) * m
        if len(units) != m:
            raise ValueError(f"{owner}: gain_units must have {m} entries, got {len(units)}")
        object.__setattr__(self, "gain_units", units)

    @property
    def n(self) -> int:
        """System DoF."""
        return self.D.shape[0]

    def index(self, name: str) -> int:
        """Position of gain ``name`` in the gains vector; ``ValueError`` if unknown."""
        if name not in self.gain_names:
            raise ValueError(f"unknown gain {name!r}; the controller's gains are {self.gain_names}")
        return self.gain_names.index(name)

    def matrices(self, gains: Any) -> tuple[np.ndarray, np.ndarray]:
        """``(Kp, Kd)`` for gains of shape ``(..., n_gains)`` → shapes ``(..., n, n)``."""
        g = np.asarray(gains, dtype=float)
        if g.shape[-1:] != (len(self.gain_names),):
            raise ValueError(
                f"AffineGains.matrices: gains must end in {len(self.gain_names)}, got {g.shape}"
            )
        Kp = self.Kp0 + np.einsum("...j,jab->...ab", g, self.Kp_basis)
        Kd = self.Kd0 + np.einsum("...j,jab->...ab", g, self.Kd_basis)
        return Kp, Kd


def affine_gains(model, point) -> AffineGains:
    """Linearise ``point`` once at zero gains and split off the controller's part.

    Parameters
    ----------
    model : codesign.model.GraspModel
    point : codesign.model.GraspPoint
        The grasp (an equilibrium); its gains become :attr:`AffineGains.gains`.

    Returns
    -------
    AffineGains
        ``Kp_basis[j] = blkdiag(0₃, Kp_c(e_j))`` from ``model.controller.matrices``.

    Raises
    ------
    ValueError
        If the gripper has no gains (a fixture: n_g = 0).
    """
    ctrl = model.controller
    if ctrl.n_gains == 0:
        raise ValueError(
            f"affine_gains: topology {model.topology.name!r} has no joints, so no gains to map"
        )
    lin = model.linearize(replace(point, gains=np.zeros(ctrl.n_gains)))
    n, m = model.n, ctrl.n_gains
    Kp_basis, Kd_basis = np.zeros((m, n, n)), np.zeros((m, n, n))
    for j in range(m):
        kp_c, kd_c = ctrl.matrices(np.eye(m)[j], model.S)
        Kp_basis[j, 3:, 3:], Kd_basis[j, 3:, 3:] = kp_c, kd_c
    return AffineGains(
        D=lin.D,
        Kp0=lin.Kp,
        Kd0=lin.Kd,
        Kp_basis=Kp_basis,
        Kd_basis=Kd_basis,
        gain_names=ctrl.gain_names,
        gains=point.gains,
        gain_units=gain_units(model),
        label=model.topology.name,
        residual=float(np.max(np.abs(lin.residual), initial=0.0)),
    )


def _as_affine(model, point) -> AffineGains:
    if isinstance(model, AffineGains):
        if point is not None:
            raise ValueError("pass either (model, point) or an AffineGains with point=None")
        return model
    if point is None:
        raise ValueError("point (a GraspPoint) is required with a GraspModel")
    return affine_gains(model, point)


# ---------------------------------------------------------------------------
# batched evaluation
# ---------------------------------------------------------------------------


def _sym(X: np.ndarray) -> np.ndarray:
    return 0.5 * (X + np.swapaxes(X, -1, -2))


def _skew(X: np.ndarray) -> np.ndarray:
    return 0.5 * (X - np.swapaxes(X, -1, -2))


def _pair(D, sym, skew, kind, workers):
    """``(α, γ)`` (kind "p") or ``(β, δ)`` (kind "d") from the split parts of Kp or Kd.

    One :func:`criterion` call when both parts have the same batch shape, else one
    per part, each on its own (smaller) batch; the other matrix is zero.
    """
    names = ("alpha", "gamma") if kind == "p" else ("beta", "delta")

    def call(X):
        zero = np.zeros_like(D)
        return (
            criterion(D, X, zero, workers=workers)
            if kind == "p"
            else criterion(D, zero, X, workers=workers)
        )

    if np.shape(sym) == np.shape(skew):
        c = call(sym + skew)
        return getattr(c, names[0]), getattr(c, names[1])
    return getattr(call(sym), names[0]), getattr(call(skew), names[1])


def _evaluate(
    aff: AffineGains, axes: Sequence[int], values: Sequence[np.ndarray], workers: int | None
) -> dict[str, np.ndarray]:
    """Criterion and decay rate on the grid ``values[0] × values[1] × …`` of gains ``axes``.

    Off-axis gains keep the design's values; chunks run over the first axis. The
    decay rate needs the whole stack. The criterion quantities do not: α depends
    on sym(Kp) only, γ on skew(Kp), β on sym(Kd), δ on skew(Kd), and each part only
    on the axes whose basis matrix has such a part, so each is evaluated by
    :func:`criterion` on its own broadcast sub-grid (in the (kpas, kdas) section α
    and β are one number, γ a column, δ a row). The margin then comes from
    :func:`criterion` on the 2-DoF system ``D = I``, ``Kp = αI + γĴ``,
    ``Kd = βI + δĴ``, whose criterion quantities are exactly α, β, γ, δ, so the
    margin has one definition (in :mod:`codesign.stability`).
    """
    k = len(axes)
    shape = tuple(len(v) for v in values)
    fixed = np.array(aff.gains)
    fixed[list(axes)] = 0.0
    Kp_fixed, Kd_fixed = aff.matrices(fixed)
    splits = (("Kp_basis", _sym), ("Kp_basis", _skew), ("Kd_basis", _sym), ("Kd_basis", _skew))
    parts0 = [_sym(Kp_fixed), _skew(Kp_fixed), _sym(Kd_fixed), _skew(Kd_fixed)]
    out = {f: np.empty(shape, dtype=bool if f == "certified" else float) for f in _FIELDS}
    rows = max(1, _CHUNK_POINTS // max(1, math.prod(shape[1:])))
    for start in range(0, shape[0], rows):
        stop = min(start + rows, shape[0])
        chunk = (stop - start, *shape[1:])
        Kp, Kd, parts = Kp_fixed, Kd_fixed, list(parts0)
        for a, j in enumerate(axes):
            v = values[a][start:stop] if a == 0 else values[a]
            g = v.reshape([len(v) if b == a else 1 for b in range(k)] + [1, 1])
            Kp = Kp + g * aff.Kp_basis[j] if np.any(aff.Kp_basis[j]) else Kp
            Kd = Kd + g * aff.Kd_basis[j] if np.any(aff.Kd_basis[j]) else Kd
            for p, (basis, split) in enumerate(splits):
                part = split(getattr(aff, basis)[j])
                if np.any(part):
                    parts[p] = parts[p] + g * part
        res = {}
        res["alpha"], res["gamma"] = _pair(aff.D, parts[0], parts[1], "p", workers)
        res["beta"], res["delta"] = _pair(aff.D, parts[2], parts[3], "d", workers)
        q = {f: np.broadcast_to(res[f], chunk)[..., None, None] for f in res}
        eye = np.eye(2)
        kp2, kd2 = q["alpha"] * eye + q["gamma"] * _J, q["beta"] * eye + q["delta"] * _J
        margin = criterion(eye, kp2, kd2, workers=workers)
        res["margin"], res["certified"] = margin.margin, margin.certified
        res["decay_rate"] = decay_rate(aff.D, Kp, Kd, workers=workers)
        for f in _FIELDS:
            out[f][start:stop] = np.broadcast_to(res[f], chunk)
    return out


def _resolution(resolution: Any, k: int) -> tuple[int, ...]:
    res = (resolution,) * k if np.ndim(resolution) == 0 else tuple(resolution)
    if len(res) != k or any(
        isinstance(r, bool) or not isinstance(r, int | np.integer) or r < 2 for r in res
    ):
        raise ValueError(f"resolution must be an int >= 2 or {k} of them, got {resolution!r}")
    return tuple(int(r) for r in res)


def auto_range(aff: AffineGains, name: str, span: float = 2.0) -> tuple[float, float]:
    """Default axis range of gain ``name`` around the design value.

    The rule: with ``v`` the design value and ``s`` a scale, the half-width is
    ``h = span · max(|v|, s)`` where ``s`` is the largest ``|gain|`` among the
    other gains of the same kind (proportional ``kp…`` or derivative ``kd…``),
    else among all other gains, else 1. A symmetric gain gets ``[v − h, v + h]``,
    cut at 0 when ``v ≥ 0`` (a negative symmetric gain destabilises); an
    anti-symmetric gain (name contains ``"as"``) gets ``[−(|v| + h), |v| + h]``,
    both signs and centred on 0, so sign symmetries (e.g. in ``kdas``) show.

    Parameters
    ----------
    aff : AffineGains
    name : str
        Gain name.
    span : float
        Half-width in units of the scale [-], > 0.

    Returns
    -------
    (float, float)
        ``(lo, hi)`` in the gain's unit.
    """
    if not (isinstance(span, int | float) and math.isfinite(span) and span > 0):
        raise ValueError(f"auto_range: span must be a finite number > 0, got {span!r}")
    j = aff.index(name)
    v = float(aff.gains[j])
    others = [i for i in range(len(aff.gain_names)) if i != j]
    same = [i for i in others if _is_derivative(aff.gain_names[i]) == _is_derivative(name)]
    scale = 0.0
    for group in (same, others):
        scale = max((abs(float(aff.gains[i])) for i in group), default=0.0)
        if scale > 0:
            break
    h = span * max(abs(v), scale if scale > 0 else 1.0)
    if is_antisymmetric(name):
        return -(abs(v) + h), abs(v) + h
    return (max(v - h, 0.0) if v >= 0 else v - h), v + h


def _axis_values(
    aff: AffineGains, name: str, rng: Any, n: int, span: float
) -> tuple[np.ndarray, tuple[float, float]]:
    lo, hi = auto_range(aff, name, span) if rng is None else rng
    lo, hi = float(lo), float(hi)
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ValueError(f"range of gain {name!r} must be finite with lo < hi, got {rng!r}")
    values = np.linspace(lo, hi, n)
    if math.isclose(lo, -hi, rel_tol=1e-15):  # make a range centred on 0 exactly mirror
        values = 0.5 * (values - values[::-1])
    return values, (lo, hi)


# ---------------------------------------------------------------------------
# results
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class EdgeDistance:
    """Distances of the design point to a region's edges along one gain.

    Attributes
    ----------
    inside : bool
        The design point is in the region (otherwise both distances are 0).
    down, up : float
        Distance to the first edge towards lower / higher gain [gain unit];
        ``inf`` when no edge lies within the swept extent.
    down_relative, up_relative : float
        The same divided by ``|design value|`` [-]; ``nan`` when the value is 0.
    """

    inside: bool
    down: float
    up: float
    down_relative: float
    up_relative: float

    @property
    def smallest(self) -> float:
        """``min(down, up)``: the distance to the nearer edge [gain unit]."""
        return min(self.down, self.up)


@dataclass(frozen=True)
class Robustness:
    """How far the design's gain ``gain`` can move before leaving each region.

    Attributes
    ----------
    gain : str
        Gain name.
    value : float
        The design value [unit].
    unit : str
        Unit of the gain.
    extent : (float, float)
        Swept range ``(lo, hi)`` [unit]; it contains ``value``.
    resolution : int
        Samples in each direction of the sweep.
    certified : EdgeDistance
        Edges of the criterion's region (``m > 0``).
    stable : EdgeDistance
        Edges of the exactly stable region (``σ > sigma_tol``).
    """

    gain: str
    value: float
    unit: str
    extent: tuple[float, float]
    resolution: int
    certified: EdgeDistance
    stable: EdgeDistance


def _first_edge(values: np.ndarray, f: np.ndarray, inside: np.ndarray) -> float:
    """Distance from ``values[0]`` to where ``inside`` first turns False along ``values``.

    The edge is interpolated linearly in ``f`` (positive inside) between the last
    inside and first outside sample, or put midway when ``f`` is not finite there.
    """
    if not inside[0]:
        return 0.0
    out = np.flatnonzero(~inside)
    if out.size == 0:
        return math.inf
    k = int(out[0])
    a, b, fa, fb = values[k - 1], values[k], f[k - 1], f[k]
    t = 0.5
    if np.isfinite(fa) and np.isfinite(fb) and fa > fb:
        t = float(np.clip(fa / (fa - fb), 0.0, 1.0))
    return float(abs(a + t * (b - a) - values[0]))


def _edge_distance(value, down_v, up_v, f_down, f_up, in_down, in_up) -> EdgeDistance:
    down = _first_edge(down_v, f_down, in_down)
    up = _first_edge(up_v, f_up, in_up)
    ref = abs(value)
    rel = (lambda d: d / ref) if ref > 0 else (lambda d: math.nan)
    return EdgeDistance(bool(in_up[0]), down, up, rel(down), rel(up))


def robustness(
    model,
    point=None,
    gain: str = "kpas",
    extent: tuple[float, float] | None = None,
    resolution: int = 1001,
    span: float = 2.0,
    *,
    sigma_tol: float = 0.0,
    workers: int | None = 1,
) -> Robustness:
    """Distances of the design's ``gain`` to the certified and the stable region's edges.

    Sweeps the gain from its design value outward in both directions with
    ``resolution`` samples each (a sweep, not a bisection: the exact boundary is
    not monotone, MODEL.md §6) and takes the *first* edge met; its position is
    interpolated linearly between the bracketing samples.

    Parameters
    ----------
    model : GraspModel or AffineGains
    point : GraspPoint or None
        The grasp; ``None`` when ``model`` is an :class:`AffineGains`.
    gain : str
        Gain name.
    extent : (float, float), optional
        Range to sweep [gain unit]; default :func:`auto_range`. Extended to
        contain the design value.
    resolution : int
        Samples per direction, >= 2.
    span : float
        See :func:`auto_range`.
    sigma_tol : float
        The exactly stable region is ``σ > sigma_tol`` [1/s].
    workers : int or None
        Threads for the batched linear algebra.

    Returns
    -------
    Robustness
    """
    return _robustness(_as_affine(model, point), gain, extent, resolution, span, sigma_tol, workers)


def _robustness(aff, gain, extent, resolution, span, sigma_tol, workers) -> Robustness:
    j = aff.index(gain)
    (res,) = _resolution(resolution, 1)
    v = float(aff.gains[j])
    _, (lo, hi) = _axis_values(aff, gain, extent, 2, span)
    lo, hi = min(lo, v), max(hi, v)
    down_v, up_v = np.linspace(v, lo, res), np.linspace(v, hi, res)
    r = _evaluate(aff, [j], [np.concatenate([down_v, up_v])], workers)
    m, s = r["margin"], r["decay_rate"] - sigma_tol
    cert, stab = r["certified"], s > 0
    d, u = slice(0, res), slice(res, 2 * res)
    return Robustness(
        gain=gain,
        value=v,
        unit=aff.gain_units[j],
        extent=(lo, hi),
        resolution=res,
        certified=_edge_distance(v, down_v, up_v, m[d], m[u], cert[d], cert[u]),
        stable=_edge_distance(v, down_v, up_v, s[d], s[u], stab[d], stab[u]),
    )


@dataclass(frozen=True)
class NamedArray:
    """One array for a results file: name, data, unit and the names of its axes."""

    name: str
    data: np.ndarray
    units: str
    dims: tuple[str, ...] = ()


@dataclass(frozen=True)
class ArrayBundle:
    """Arrays and attributes of a result, ready for HDF5 (``/maps/<name>``).

    Attributes
    ----------
    arrays : tuple of NamedArray
        The axes (1-D, named after the gains: use them as dimension scales) and
        the values on the grid.
    attrs : mapping
        Scalars and strings (read-only).
    """

    arrays: tuple[NamedArray, ...]
    attrs: Mapping[str, Any]

    def array(self, name: str) -> NamedArray:
        """The array called ``name``."""
        for a in self.arrays:
            if a.name == name:
                return a
        raise ValueError(f"no array {name!r}; have {[a.name for a in self.arrays]}")


@dataclass(frozen=True, eq=False)
class GainMap:
    """Criterion and exact stability on a grid of gains through the design point.

    Attributes
    ----------
    axes : tuple of str
        Gain names of the grid axes (two for a section).
    values : tuple of ndarray
        1-D axis values [``units``].
    units : tuple of str
        Units of the axes, e.g. ``"N*m/rad"``.
    gain_names, gain_units : tuple of str
        All gains of the controller and their units.
    gains : ndarray (n_gains,)
        The design's gains; off-axis gains are fixed at these values.
    margin : ndarray, grid shape
        Criterion margin ``m`` [-] (``-inf`` where α ≤ 0 or β ≤ 0).
    certified : ndarray of bool, grid shape
        The criterion certifies stability (``m > 0``).
    decay_rate : ndarray, grid shape
        Exact ``σ = −max Re λ(A)`` [1/s].
    alpha, beta, gamma, delta : ndarray, grid shape
        Criterion quantities [1/s², 1/s, 1/s², 1/s].
    robustness : tuple of Robustness
        Per axis: the design's distances to the region edges.
    sigma_tol : float
        Exactly stable means ``σ > sigma_tol`` [1/s].
    label : str
        Where the map comes from (topology name).
    """

    axes: tuple[str, ...]
    values: tuple[np.ndarray, ...]
    units: tuple[str, ...]
    gain_names: tuple[str, ...]
    gain_units: tuple[str, ...]
    gains: np.ndarray
    margin: np.ndarray
    certified: np.ndarray
    decay_rate: np.ndarray
    alpha: np.ndarray
    beta: np.ndarray
    gamma: np.ndarray
    delta: np.ndarray
    robustness: tuple[Robustness, ...]
    sigma_tol: float = 0.0
    label: str = ""

    def __post_init__(self) -> None:
        for name in ("gains", *_FIELDS):
            getattr(self, name).flags.writeable = False
        for v in self.values:
            v.flags.writeable = False

    @property
    def shape(self) -> tuple[int, ...]:
        """Grid shape."""
        return self.margin.shape

    @property
    def stable(self) -> np.ndarray:
        """Exactly stable grid points: ``decay_rate > sigma_tol``."""
        return self.decay_rate > self.sigma_tol

    @property
    def design(self) -> np.ndarray:
        """The design point's coordinates on the axes [``units``]."""
        return np.array([self.gains[self.gain_names.index(a)] for a in self.axes])

    @property
    def fixed_gains(self) -> tuple[tuple[str, float, str], ...]:
        """``(name, value, unit)`` of each gain held fixed off the axes."""
        return tuple(
            (n, float(g), u)
            for n, g, u in zip(self.gain_names, self.gains, self.gain_units, strict=True)
            if n not in self.axes
        )

    def to_arrays(self) -> ArrayBundle:
        """Named arrays with units and axis names, plus scalar attributes, for HDF5."""
        dims = tuple(self.axes)
        arrays = [
            NamedArray(a, v, u, (a,))
            for a, v, u in zip(self.axes, self.values, self.units, strict=True)
        ]
        arrays += [NamedArray(f, getattr(self, f), _VALUE_UNITS[f], dims) for f in _FIELDS]
        attrs: dict[str, Any] = {
            "axes": list(self.axes),
            "gain_names": list(self.gain_names),
            "gain_units": list(self.gain_units),
            "gains": np.array(self.gains),
            "sigma_tol": self.sigma_tol,
            "label": self.label,
        }
        for r in self.robustness:
            for region in ("certified", "stable"):
                e = getattr(r, region)
                for key in ("inside", "down", "up", "down_relative", "up_relative"):
                    attrs[f"robustness_{r.gain}_{region}_{key}"] = getattr(e, key)
            attrs[f"robustness_{r.gain}_extent"] = np.array(r.extent)
        return ArrayBundle(tuple(arrays), types.MappingProxyType(attrs))


def _gain_map(aff, axes, ranges, resolution, span, robust_resolution, sigma_tol, workers):
    res = _resolution(resolution, len(axes))
    if ranges is None:
        ranges = (None,) * len(axes)
    if len(ranges) != len(axes):
        raise ValueError(f"ranges must have {len(axes)} (lo, hi) pairs or None, got {ranges!r}")
    if len(set(axes)) != len(axes):
        raise ValueError(f"axes must be distinct gains, got {axes}")
    idx = [aff.index(a) for a in axes]
    vals, extents = zip(
        *(_axis_values(aff, a, r, n, span) for a, r, n in zip(axes, ranges, res, strict=True)),
        strict=True,
    )
    out = _evaluate(aff, idx, vals, workers)
    rob = tuple(
        _robustness(aff, a, e, robust_resolution, span, sigma_tol, workers)
        for a, e in zip(axes, extents, strict=True)
    )
    return GainMap(
        axes=tuple(axes),
        values=tuple(vals),
        units=tuple(aff.gain_units[j] for j in idx),
        gain_names=aff.gain_names,
        gain_units=aff.gain_units,
        gains=np.array(aff.gains),
        robustness=rob,
        sigma_tol=float(sigma_tol),
        label=aff.label,
        **out,
    )


def gain_section(
    model,
    point=None,
    axes: tuple[str, str] = ("kpas", "kdas"),
    ranges: Sequence[tuple[float, float] | None] | None = None,
    resolution: int | tuple[int, int] = 61,
    span: float = 2.0,
    *,
    robust_resolution: int = 1001,
    sigma_tol: float = 0.0,
    workers: int | None = 1,
) -> GainMap:
    """2-D cross-section of the gain space through the design's gains (Figure 2).

    Parameters
    ----------
    model : GraspModel or AffineGains
        The grasp model (linearised once here), or an already split system.
    point : GraspPoint or None
        The grasp, an equilibrium; its gains are the design point. ``None`` when
        ``model`` is an :class:`AffineGains`.
    axes : (str, str)
        Any two gain names of the controller, e.g. ``("kpas", "kdas")``.
    ranges : ((lo, hi) or None, (lo, hi) or None), optional
        Axis ranges [gain units]; ``None`` picks one by :func:`auto_range`.
    resolution : int or (int, int)
        Grid points per axis, >= 2.
    span : float
        Half-width of automatic ranges in units of the gain scale (see
        :func:`auto_range`).
    robust_resolution : int
        Samples per direction of the fine sweeps behind :attr:`GainMap.robustness`.
    sigma_tol : float
        Exactly stable means ``σ > sigma_tol`` [1/s].
    workers : int or None
        Threads for the batched linear algebra (``None``: one per core).

    Returns
    -------
    GainMap
        Arrays of shape ``resolution``: axis 0 is ``axes[0]``.

    Raises
    ------
    ValueError
        Unknown gain name, repeated axis, bad range or resolution, no gains.
    """
    if len(axes) != 2:
        raise ValueError(f"gain_section: axes must be two gain names, got {axes!r}")
    aff = _as_affine(model, point)
    return _gain_map(
        aff, tuple(axes), ranges, resolution, span, robust_resolution, sigma_tol, workers
    )


def gain_grid(
    model,
    point=None,
    resolution: int | Sequence[int] = 11,
    axes: Sequence[str] | None = None,
    ranges: Sequence[tuple[float, float] | None] | None = None,
    span: float = 2.0,
    *,
    robust_resolution: int = 1001,
    sigma_tol: float = 0.0,
    workers: int | None = 1,
) -> GainMap:
    """Full N-D grid over ``axes`` (default: every gain, 4-D for the scalar structure).

    Parameters are those of :func:`gain_section`; ``axes`` may name any number
    of distinct gains. At most 5·10⁶ grid points.

    Returns
    -------
    GainMap
        Arrays of shape ``(n_1, …, n_k)`` in the order of ``axes``.
    """
    aff = _as_affine(model, point)
    axes = tuple(aff.gain_names if axes is None else axes)
    if not axes:
        raise ValueError("gain_grid: axes must name at least one gain")
    res = _resolution(resolution, len(axes))
    if math.prod(res) > _MAX_POINTS:
        raise ValueError(f"gain_grid: {math.prod(res)} grid points exceed {_MAX_POINTS}")
    return _gain_map(aff, axes, ranges, res, span, robust_resolution, sigma_tol, workers)


@dataclass(frozen=True, eq=False)
class GainSweep:
    """Criterion and exact decay rate along one gain, the others at the design values.

    Attributes
    ----------
    gain, unit : str
        Swept gain and its unit.
    values : ndarray (N,)
        Gain values [unit].
    design_value : float
        The design's value of the gain [unit].
    margin, certified, decay_rate, alpha, beta, gamma, delta : ndarray (N,)
        As in :class:`GainMap`.
    """

    gain: str
    unit: str
    values: np.ndarray
    design_value: float
    margin: np.ndarray
    certified: np.ndarray
    decay_rate: np.ndarray
    alpha: np.ndarray
    beta: np.ndarray
    gamma: np.ndarray
    delta: np.ndarray

    def __post_init__(self) -> None:
        for name in ("values", *_FIELDS):
            getattr(self, name).flags.writeable = False

    def sign_changes(self, quantity: str = "margin") -> np.ndarray:
        """Gain values where ``margin`` (or ``decay_rate``) changes sign [unit].

        Interpolated linearly between neighbouring samples, or midway when one
        of them is not finite (margin ``-inf``).
        """
        if quantity not in ("margin", "decay_rate"):
            raise ValueError(f"quantity must be 'margin' or 'decay_rate', got {quantity!r}")
        f = getattr(self, quantity)
        pos = f > 0
        out = []
        for k in np.flatnonzero(pos[1:] != pos[:-1]):
            a, b, fa, fb = self.values[k], self.values[k + 1], f[k], f[k + 1]
            t = fa / (fa - fb) if np.isfinite(fa) and np.isfinite(fb) and fa != fb else 0.5
            out.append(a + t * (b - a))
        return np.array(out)


def sweep(model, point=None, gain: str = "kpas", values: Any = None, *, workers=1) -> GainSweep:
    """Margin and decay rate along one gain (the plot of criterion against eigenvalues).

    Parameters
    ----------
    model : GraspModel or AffineGains
    point : GraspPoint or None
    gain : str
        Gain name.
    values : array_like (N,), optional
        Gain values [unit]; default 401 points over :func:`auto_range`.
    workers : int or None
        Threads for the batched linear algebra.

    Returns
    -------
    GainSweep
    """
    aff = _as_affine(model, point)
    j = aff.index(gain)
    if values is None:
        values, _ = _axis_values(aff, gain, None, 401, 2.0)
    v = np.array(values, dtype=float).reshape(-1)
    if v.size == 0 or not np.all(np.isfinite(v)):
        raise ValueError(f"sweep: values must be a non-empty finite 1-D array, got {values!r}")
    out = _evaluate(aff, [j], [v], workers)
    return GainSweep(gain, aff.gain_units[j], v, float(aff.gains[j]), **out)


# ---------------------------------------------------------------------------
# grasp regions on the boundary (seed 004)
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Arc:
    """A contiguous run of feasible samples on a closed boundary.

    Attributes
    ----------
    start, end : float
        Arc-length fractions of the first and last feasible sample, counter-
        clockwise [-]; ``end < start`` when the arc runs through s = 1 ≡ 0.
    lower, upper : float
        The arc's cell edges (half-way to the infeasible neighbours) [-].
    indices : tuple of int
        The samples, in counter-clockwise order.
    extent : float
        Fraction of the perimeter the arc's cells cover [-], in (0, 1].
    midpoint : float
        Centre of the arc, half-way from ``lower`` to ``upper`` [-] (``nan``
        for the whole boundary): the position farthest from both edges.
    """

    start: float
    end: float
    lower: float
    upper: float
    indices: tuple[int, ...]
    extent: float
    midpoint: float

    @property
    def full(self) -> bool:
        """The arc is the whole boundary."""
        return self.extent >= 1.0 - 1e-12

    def contains(self, s: float) -> bool:
        """Whether fraction ``s`` lies between the arc's edges (modulo 1)."""
        return self.full or (float(s) - self.lower) % 1.0 <= (self.upper - self.lower) % 1.0


def stable_arcs(s: Any, feasible_mask: Any) -> tuple[Arc, ...]:
    """Contiguous feasible runs of a periodic 1-D mask on a closed boundary.

    Parameters
    ----------
    s : array_like (N,)
        Arc-length fractions of the samples, strictly increasing in [0, 1) [-].
    feasible_mask : array_like of bool (N,)

    Returns
    -------
    tuple of Arc
        Largest ``extent`` first (ties: by ``start``). A run through the last
        and the first sample is one arc (wrap-around at s = 1).
    """
    s = np.asarray(s, dtype=float).reshape(-1)
    mask = np.asarray(feasible_mask).reshape(-1)
    if mask.dtype != bool:
        raise ValueError(f"stable_arcs: feasible_mask must be boolean, got dtype {mask.dtype}")
    if mask.shape != s.shape or s.size == 0:
        raise ValueError(f"stable_arcs: s {s.shape} and mask {mask.shape} must match, non-empty")
    if not (np.all(np.isfinite(s)) and s[0] >= 0 and s[-1] < 1 and np.all(np.diff(s) > 0)):
        raise ValueError("stable_arcs: s must be strictly increasing in [0, 1)")
    n = s.size
    edges = 0.5 * (s + np.roll(s, -1) + np.where(np.arange(n) == n - 1, 1.0, 0.0)) % 1.0
    width = (edges - np.roll(edges, 1)) % 1.0  # cell j is [edges[j-1], edges[j]]
    if n == 1:
        width = np.ones(1)
    if mask.all():
        return (
            Arc(
                float(s[0]),
                float(s[-1]),
                float(edges[-1]),
                float(edges[-1]),
                tuple(range(n)),
                1.0,
                math.nan,
            ),
        )
    first = int(np.flatnonzero(~mask)[0])  # rotate so that the runs do not wrap
    order = np.roll(np.arange(n), -first)
    arcs = []
    m = mask[order]
    starts = np.flatnonzero(m & ~np.roll(m, 1))
    for a in starts:
        b = a
        while b + 1 < n and m[b + 1]:
            b += 1
        idx = tuple(int(i) for i in order[a : b + 1])
        lower, upper = float(edges[idx[0] - 1]), float(edges[idx[-1]])
        extent = float(np.sum(width[list(idx)]))
        mid = (lower + 0.5 * ((upper - lower) % 1.0)) % 1.0
        arcs.append(Arc(float(s[idx[0]]), float(s[idx[-1]]), lower, upper, idx, extent, mid))
    return tuple(sorted(arcs, key=lambda arc: (-arc.extent, arc.start)))


@dataclass(frozen=True, eq=False)
class Region:
    """A connected region of a periodic 2-D mask.

    Attributes
    ----------
    label : int
        Its label in :attr:`RegionMap.labels` (1 = largest).
    cells : ndarray (size, 2) of int
        Grid indices ``(i, j)`` of its cells.
    size : int
        Number of cells.
    fraction : float
        ``size`` over the number of grid cells [-].
    interior_cell : (int, int)
        The cell farthest from the region's edge (periodic distance): the most
        robust choice inside the region.
    interior_depth : float
        That distance in cells (Euclidean; ``inf`` when the mask is all True).
    """

    label: int
    cells: np.ndarray
    size: int
    fraction: float
    interior_cell: tuple[int, int]
    interior_depth: float


@dataclass(frozen=True, eq=False)
class RegionMap:
    """Connected components of a periodic 2-D mask.

    Attributes
    ----------
    labels : ndarray of int, mask shape
        0 outside the mask, else the :class:`Region` label.
    regions : tuple of Region
        Largest first.
    periodic : (bool, bool)
        Which axes wrap around.
    """

    labels: np.ndarray
    regions: tuple[Region, ...]
    periodic: tuple[bool, bool]


def _find(parent: dict[int, int], a: int) -> int:
    while parent[a] != a:
        parent[a] = parent[parent[a]]
        a = parent[a]
    return a


def stable_regions(
    mask2d: Any, *, periodic: tuple[bool, bool] = (True, True), connectivity: int = 1
) -> RegionMap:
    """Connected feasible regions of a 2-D mask on a torus (e.g. contact positions s₁, s₂).

    Labels with :func:`scipy.ndimage.label`, then merges the labels that touch
    across each periodic edge (with ``connectivity=2`` also diagonally).

    Parameters
    ----------
    mask2d : array_like of bool (n1, n2)
    periodic : (bool, bool)
        Whether axis 0 / axis 1 wrap around (s = 1 ≡ 0).
    connectivity : {1, 2}
        1: edge neighbours; 2: also diagonal neighbours.

    Returns
    -------
    RegionMap
    """
    mask = np.asarray(mask2d)
    if mask.dtype != bool or mask.ndim != 2 or mask.size == 0:
        raise ValueError(
            f"stable_regions: mask2d must be a non-empty 2-D boolean array, got "
            f"{mask.dtype} {mask.shape}"
        )
    if connectivity not in (1, 2):
        raise ValueError(f"stable_regions: connectivity must be 1 or 2, got {connectivity!r}")
    periodic = (bool(periodic[0]), bool(periodic[1]))
    structure = scipy.ndimage.generate_binary_structure(2, connectivity)
    raw, count = scipy.ndimage.label(mask, structure=structure)
    parent = {i: i for i in range(1, count + 1)}
    n1, n2 = mask.shape
    shifts = (0,) if connectivity == 1 else (-1, 0, 1)
    for axis in (0, 1):
        if not periodic[axis]:
            continue
        first = raw[0, :] if axis == 0 else raw[:, 0]
        last = raw[-1, :] if axis == 0 else raw[:, -1]
        length, other_periodic = (n2, periodic[1]) if axis == 0 else (n1, periodic[0])
        for shift in shifts:
            for i in range(length):
                j = i + shift
                if not 0 <= j < length:
                    if not other_periodic:
                        continue
                    j %= length
                a, b = int(first[i]), int(last[j])
                if a and b:
                    ra, rb = _find(parent, a), _find(parent, b)
                    if ra != rb:
                        parent[max(ra, rb)] = min(ra, rb)
    roots = np.array([0] + [_find(parent, i) for i in range(1, count + 1)])
    merged = roots[raw]
    # periodic distance to the nearest cell outside the mask, by tiling
    reps = (3 if periodic[0] else 1, 3 if periodic[1] else 1)
    if mask.all():
        depth = np.full(mask.shape, np.inf)
    else:
        tiled = scipy.ndimage.distance_transform_edt(np.tile(mask, reps))
        o1, o2 = (n1 if periodic[0] else 0), (n2 if periodic[1] else 0)
        depth = tiled[o1 : o1 + n1, o2 : o2 + n2]
    unique = [r for r in np.unique(merged) if r]
    sizes = {r: int(np.sum(merged == r)) for r in unique}
    ordered = sorted(unique, key=lambda r: (-sizes[r], tuple(np.argwhere(merged == r)[0])))
    labels = np.zeros(mask.shape, dtype=int)
    regions = []
    for new, r in enumerate(ordered, start=1):
        inside = merged == r
        labels[inside] = new
        cells = np.argwhere(inside)
        best = cells[int(np.argmax(depth[inside]))]
        regions.append(
            Region(
                label=new,
                cells=cells,
                size=sizes[r],
                fraction=sizes[r] / mask.size,
                interior_cell=(int(best[0]), int(best[1])),
                interior_depth=float(depth[best[0], best[1]]),
            )
        )
    labels.flags.writeable = False
    return RegionMap(labels=labels, regions=tuple(regions), periodic=periodic)
