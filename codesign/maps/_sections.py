"""Gain maps: sections, N-D grids, sweeps and robustness, with their result types
(private; re-exported by :mod:`codesign.maps`).

Import convention::

    import codesign as cds
    from codesign.maps import gain_section, sweep
"""

from __future__ import annotations

import math
import types
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from codesign.maps._gains import (
    _FIELDS,
    _MAX_POINTS,
    _VALUE_UNITS,
    _as_affine,
    _axis_values,
    _evaluate,
    _resolution,
)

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
