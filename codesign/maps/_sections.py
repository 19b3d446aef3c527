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

from codesign.errors import ModelError
from codesign.maps._gains import (
    _FIELDS,
    _MAX_POINTS,
    _VALUE_UNITS,
    AffineGains,
    _as_affine,
    _axis_values,
    _check_range,
    _evaluate,
    _resolution,
    _spans,
    auto_range,
    search_range,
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
    return _edge_distance_from(value, bool(in_up[0]), down, up)


def _edge_distance_from(value, inside, down, up) -> EdgeDistance:
    ref = abs(value)
    rel = (lambda d: d / ref) if ref > 0 else (lambda d: math.nan)
    return EdgeDistance(bool(inside), down, up, rel(down), rel(up))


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
    return _robustness_along(aff, j, (lo, hi), down_v, up_v, res, sigma_tol, workers)


def _robustness_along(aff, j, extent, down_v, up_v, res, sigma_tol, workers) -> Robustness:
    """Edge distances from samples running outward from the design value (both start at it)."""
    v = float(aff.gains[j])
    r = _evaluate(aff, [j], [np.concatenate([down_v, up_v])], workers)
    m, s = r["margin"], r["decay_rate"] - sigma_tol
    cert, stab = r["certified"], s > 0
    d, u = slice(0, down_v.size), slice(down_v.size, down_v.size + up_v.size)
    return Robustness(
        gain=aff.gain_names[j],
        value=v,
        unit=aff.gain_units[j],
        extent=(float(extent[0]), float(extent[1])),
        resolution=res,
        certified=_edge_distance(v, down_v, up_v, m[d], m[u], cert[d], cert[u]),
        stable=_edge_distance(v, down_v, up_v, s[d], s[u], stab[d], stab[u]),
    )


def _line_robustness(aff, gain, extent, resolution, sigma_tol, workers) -> Robustness:
    """:func:`robustness` on samples that bracket an edge finely at any distance.

    Per direction, ``resolution`` evenly spaced distances from the design value to
    the end of ``extent`` merged with as many geometrically spaced ones from 10⁻⁶
    of that length (an edge close to the design value is found as reliably as one
    far away); the bracket of each first edge is then swept again with
    ``resolution`` samples before the linear interpolation.
    :attr:`Robustness.resolution` is the larger sample count of the two
    directions (without the refinement).
    """
    j = aff.index(gain)
    (res,) = _resolution(resolution, 1)
    v = float(aff.gains[j])
    lo, hi = min(extent[0], v), max(extent[1], v)

    def distances(length: float) -> np.ndarray:
        if not length > 0:
            return np.zeros(1)
        even = np.linspace(0.0, length, res)
        return np.unique(np.concatenate([even, np.geomspace(1e-6 * length, length, res)]))

    sides = (v - distances(v - lo), v + distances(hi - v))
    r = _evaluate(aff, [j], [np.concatenate(sides)], workers)
    cut = sides[0].size
    edges = {}
    for region in ("certified", "stable"):
        f = r["margin"] if region == "certified" else r["decay_rate"] - sigma_tol
        inside = r["certified"] if region == "certified" else f > 0
        dist = []
        for vals, part in ((sides[0], slice(0, cut)), (sides[1], slice(cut, None))):
            d = _first_edge(vals, f[part], inside[part])
            if math.isfinite(d) and d > 0:  # sweep the bracket again
                k = int(np.flatnonzero(~inside[part])[0])
                fine = np.linspace(vals[k - 1], vals[k], res)
                rf = _evaluate(aff, [j], [fine], workers)
                ff = rf["margin"] if region == "certified" else rf["decay_rate"] - sigma_tol
                fi = rf["certified"] if region == "certified" else ff > 0
                d = abs(vals[k - 1] - v) + _first_edge(fine, ff, fi)
            dist.append(float(d))
        edges[region] = _edge_distance_from(v, bool(inside[0]), *dist)
    n = max(s.size for s in sides)
    return Robustness(gain, v, aff.gain_units[j], (lo, hi), n, edges["certified"], edges["stable"])


# ---------------------------------------------------------------------------
# framing: axis ranges from the regions' edges
# ---------------------------------------------------------------------------

_FRAME_REGIONS = ("certified", "stable")
_PROBE = 41
"""Grid points per axis of the probe section behind the fill check of :func:`framed_ranges`."""
_SEARCH_SPAN = 100.0
"""Default half-width of the edge searches, in units of the gain scale (see auto_range)."""
_FILL = 0.3
"""Default least share of a 2-D frame the framed region should fill."""
_CROPS = np.geomspace(1.0, 1e-3, 31)[1:]
"""Crop factors tried by :func:`framed_ranges`, largest first (each 0.79 of the last)."""


@dataclass(frozen=True, eq=False)
class FramedRanges(Sequence):
    """Axis ranges that frame a stability region, and how each was found.

    A sequence of ``(lo, hi)`` pairs (one per axis), so it can be passed as
    ``ranges`` to :func:`gain_section` and :func:`gain_grid`. Made by
    :func:`framed_ranges`.

    Attributes
    ----------
    axes : tuple of str
        Gain names.
    ranges : tuple of (float, float)
        ``(lo, hi)`` per axis [``units``], finite, ``lo < hi``; each contains the
        design value.
    units : tuple of str
        Units of the axes, e.g. ``"N*m/rad"``.
    which : str
        The region asked for: ``"certified"`` or ``"stable"``.
    region : str
        The region framed: ``which``; ``"stable"`` when ``which`` is
        ``"certified"`` but the criterion does not certify the design; ``"none"``
        when the design is in neither (then every range is :func:`auto_range`'s).
    sources : tuple of str
        Per axis, in words: the edges used, the fall-backs, the crop.
    fallback : tuple of bool
        Per axis: an end of the range is not at a found edge (no edge within the
        search range on that side, or no region at the design).
    crop : tuple of float
        Per axis: the factor the range was shrunk by about the design value so
        that the region fills the frame (1.0: not cropped).
    fill : float
        Fraction of a 41 × 41 probe grid over the (2-D) frame that is in
        ``region`` [-]; ``nan`` for other dimensions or without a region.
    margin : float
        Room on each side beyond a found edge, as a fraction of the region's
        extent on that axis [-].
    robustness : tuple of Robustness
        The 1-D sweeps through the design point the ranges come from, one per
        axis, over the search ranges.
    """

    axes: tuple[str, ...]
    ranges: tuple[tuple[float, float], ...]
    units: tuple[str, ...]
    which: str
    region: str
    sources: tuple[str, ...]
    fallback: tuple[bool, ...]
    crop: tuple[float, ...]
    fill: float
    margin: float
    robustness: tuple[Robustness, ...]

    def __len__(self) -> int:
        return len(self.ranges)

    def __getitem__(self, i):
        return self.ranges[i]

    def __iter__(self):
        return iter(self.ranges)


def _check_axes(aff: AffineGains, axes: Any) -> tuple[str, ...]:
    if isinstance(axes, str):
        raise ModelError(f"axes must be a sequence of gain names, got {axes!r}")
    axes = tuple(str(a) for a in axes)
    if not axes:
        raise ModelError("axes must name at least one gain")
    if len(set(axes)) != len(axes):
        raise ModelError(f"axes must be distinct gains, got {axes}")
    for a in axes:
        aff.index(a)
    return axes


def _fmt(x: float) -> str:
    return f"{x:.4g}"


def _crop(rng: tuple[float, float], v: float, c: float) -> tuple[float, float]:
    """``rng`` shrunk by the factor ``c`` about ``v`` (``v`` inside ``rng``)."""
    return v - c * (v - rng[0]), v + c * (rng[1] - v)


def _fill(aff, idx, rngs, region, sigma_tol, workers) -> float:
    """Fraction of a ``_PROBE``-point grid over ``rngs`` inside ``region``."""
    out = _evaluate(aff, idx, [np.linspace(lo, hi, _PROBE) for lo, hi in rngs], workers)
    mask = out["certified"] if region == "certified" else out["decay_rate"] > sigma_tol
    return float(np.mean(mask))


def _frame_axis(aff, rob, region, margin, span) -> tuple[tuple[float, float], str, bool]:
    """Range, its description and the fall-back flag of one axis framed on ``region``."""
    name = rob.gain
    auto = auto_range(aff, name, span)
    s_lo, s_hi = rob.extent
    within = f"within the search range [{_fmt(s_lo)}, {_fmt(s_hi)}]"
    if region == "none":
        return auto, f"auto_range (span {span:g}): the design is in neither region", True
    e, v = getattr(rob, region), rob.value
    found_lo, found_hi = math.isfinite(e.down), math.isfinite(e.up)
    a = v - e.down if found_lo else max(auto[0], s_lo)
    b = v + e.up if found_hi else min(auto[1], s_hi)
    if not (found_lo or found_hi) or not b - a > 0:
        return auto, f"auto_range (span {span:g}): no {region} edge {within}", True
    w = b - a
    lo = a - margin * w if found_lo else a
    hi = b + margin * w if found_hi else b
    pct = f"{margin:.0%} margin"
    if found_lo and found_hi:
        return (lo, hi), f"{region} edges at {_fmt(a)} and {_fmt(b)}, {pct}", False
    if found_lo:
        text = f"{region} edge below at {_fmt(a)}, {pct}; none above {within}: auto_range end"
    else:
        text = f"{region} edge above at {_fmt(b)}, {pct}; none below {within}: auto_range end"
    return (lo, hi), f"{text} {_fmt(b if found_lo else a)} (span {span:g})", True


def _frame(aff, axes, explicit, which, margin, spans, search, search_span, fill, resolution,
           sigma_tol, workers) -> FramedRanges:  # fmt: skip
    """:func:`framed_ranges` with explicit ranges kept on the axes where ``explicit`` has one."""
    k = len(axes)
    if which not in _FRAME_REGIONS:
        raise ModelError(f"which must be 'certified' or 'stable', got {which!r}")
    if isinstance(margin, bool) or not (
        isinstance(margin, int | float) and math.isfinite(margin) and margin >= 0
    ):
        raise ModelError(f"margin must be a finite number >= 0, got {margin!r}")
    if isinstance(fill, bool) or not (isinstance(fill, int | float) and 0 <= fill < 1):
        raise ModelError(f"fill must be a number in [0, 1), got {fill!r}")
    if search is None:
        search = (None,) * k
    if len(search) != k:
        raise ModelError(f"search must have {k} (lo, hi) pairs or None, got {search!r}")
    searches = [
        search_range(aff, a, search_span) if s is None else _check_range(a, s)
        for a, s in zip(axes, search, strict=True)
    ]
    robs = tuple(
        _line_robustness(aff, a, s, resolution, sigma_tol, workers)
        for a, s in zip(axes, searches, strict=True)
    )
    if getattr(robs[0], which).inside:
        region = which
    elif robs[0].stable.inside:
        region = "stable"
    else:
        region = "none"
    ranges, sources, fallback = [], [], []
    for a, rob, sp, ex in zip(axes, robs, spans, explicit, strict=True):
        if ex is not None:
            rng, text, fb = _check_range(a, ex), "explicit", False
        else:
            rng, text, fb = _frame_axis(aff, rob, region, float(margin), sp)
            if region != which:
                text = f"the design is not {which}: {text}"
        ranges.append(rng)
        sources.append(text)
        fallback.append(fb)
    crop = [1.0] * k
    filled = math.nan
    if k == 2 and region != "none":
        idx = [aff.index(a) for a in axes]
        filled = _fill(aff, idx, ranges, region, sigma_tol, workers)
        for i in (1, 0):  # the second axis (y of a plot) first
            if filled >= fill or explicit[i] is not None:
                continue
            for c in _CROPS:
                trial = list(ranges)
                trial[i] = _crop(ranges[i], robs[i].value, float(c))
                f = _fill(aff, idx, trial, region, sigma_tol, workers)
                if f >= fill:
                    ranges[i], crop[i], filled = trial[i], float(c), f
                    sources[i] += (
                        f"; cropped to {c:.2g} of that about the design value so that the "
                        f"{region} region fills {f:.0%} of the frame"
                    )
                    break
    return FramedRanges(
        axes=tuple(axes),
        ranges=tuple((float(lo), float(hi)) for lo, hi in ranges),
        units=tuple(aff.gain_units[aff.index(a)] for a in axes),
        which=which,
        region=region,
        sources=tuple(sources),
        fallback=tuple(fallback),
        crop=tuple(crop),
        fill=filled,
        margin=float(margin),
        robustness=robs,
    )


def framed_ranges(
    model,
    point=None,
    axes: Sequence[str] = ("kpas", "kdas"),
    which: str = "certified",
    margin: float = 0.25,
    *,
    span: float | Sequence[float] = 2.0,
    search: Sequence[tuple[float, float] | None] | None = None,
    search_span: float = _SEARCH_SPAN,
    fill: float = _FILL,
    resolution: int = 1001,
    sigma_tol: float = 0.0,
    workers: int | None = 1,
) -> FramedRanges:
    """Axis ranges that frame the certified (or the exactly stable) region of a design.

    Per axis, a 1-D sweep through the design point along that gain finds the
    region's first edge below and above the design value (:func:`robustness`'s
    rule, on samples that bracket an edge finely at any distance, over the
    search range); the range runs from the lower to the upper edge, widened on
    each side by ``margin`` times the region's extent. Anti-symmetric gains are
    searched over both signs. Where no edge lies within the search range on a
    side, that end is :func:`auto_range`'s (or the search range's, if nearer)
    and :attr:`FramedRanges.fallback` says so; with no edge on either side the
    whole range is :func:`auto_range`'s. No range is ever infinite or NaN.

    A 2-D region may be much thinner off the axes through the design than on
    them (the criterion region of the (kpas, kdas) section can be a cross: its
    kdas-extent at the design's kpas collapses a little off it). So for two
    axes the region's share of the frame is measured on a 41 × 41 probe grid
    and, if it is below ``fill``, the second axis (y of a plot) is shrunk about
    the design value by the mildest factor 0.79ᵏ (down to 10⁻³) that brings the
    share to ``fill``; only if no such factor exists is the first axis shrunk
    instead. The first axis is the one a section is about (``("kpas",
    "kdas")``: kpas's certified band), so it keeps its edges in view.

    Parameters
    ----------
    model : GraspModel or AffineGains
    point : GraspPoint or None
        The grasp; ``None`` when ``model`` is an :class:`AffineGains`.
    axes : sequence of str
        Gain names, one range each.
    which : {"certified", "stable"}
        The region to frame: the criterion's (``m > 0``) or the exactly stable
        one (``σ > sigma_tol``). If the criterion does not certify the design,
        ``"certified"`` frames the exactly stable region (see
        :attr:`FramedRanges.region`).
    margin : float
        Room beyond each found edge, in units of the region's extent [-], >= 0.
        With 0.25 a region bounded on both sides spans 2/3 of its axis.
    span : float or sequence of float
        :func:`auto_range`'s half-width for the fall-backs, one for all axes or
        one per axis [-].
    search : sequence of (lo, hi) or None, optional
        Per axis, where to look for edges [gain units], e.g. the study's gain
        bounds; ``None`` entries (default) use :func:`search_range` with
        ``search_span``.
    search_span : float
        Half-width of the default search ranges in units of the gain scale [-]
        (see :func:`auto_range`). The default, 100, reaches far beyond the map
        ranges; the geometric samples keep near edges as finely resolved.
    fill : float
        Least share of a 2-D frame the region should fill [-], in [0, 1); 0
        never crops.
    resolution : int
        Evenly spaced samples per direction of each sweep (as many again are
        spaced geometrically), >= 2.
    sigma_tol : float
        Exactly stable means ``σ > sigma_tol`` [1/s].
    workers : int or None
        Threads for the batched linear algebra.

    Returns
    -------
    FramedRanges
        ``ranges`` in the gains' units (``N*m/rad`` for ``kp…`` of revolute
        joints, ``N*m*s/rad`` for ``kd…``; see :func:`gain_units`).

    Raises
    ------
    codesign.errors.ModelError
        Unknown or repeated gain, bad ``which``, ``margin``, ``fill``, span or
        search range.
    """
    aff = _as_affine(model, point)
    axes = _check_axes(aff, axes)
    k = len(axes)
    return _frame(aff, axes, (None,) * k, which, margin, _spans(span, k), search, search_span,
                  fill, resolution, sigma_tol, workers)  # fmt: skip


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
        raise ModelError(f"no array {name!r}; have {[a.name for a in self.arrays]}")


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
    range_sources : tuple of str
        Per axis, how its range was chosen: ``"explicit"``, ``"auto_range (span
        …)"`` or the framing's description (:attr:`FramedRanges.sources`);
        empty for a map rebuilt from a file that does not record it.
    framing : FramedRanges or None
        The framing behind the ranges, if any.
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
    range_sources: tuple[str, ...] = ()
    framing: FramedRanges | None = None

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
        for a, text in zip(self.axes, self.range_sources, strict=False):
            attrs[f"range_source_{a}"] = text
        if self.framing is not None:
            f = self.framing
            attrs["frame_region"] = f.region
            attrs["frame_fill"] = f.fill
            for a, fb, c in zip(f.axes, f.fallback, f.crop, strict=True):
                attrs[f"range_fallback_{a}"] = fb
                attrs[f"range_crop_{a}"] = c
        return ArrayBundle(tuple(arrays), types.MappingProxyType(attrs))


_FRAMES = ("certified", "stable", "auto")


def _gain_map(aff, axes, ranges, resolution, span, robust_resolution, sigma_tol, workers,
              frame, frame_margin):  # fmt: skip
    k = len(axes)
    res = _resolution(resolution, k)
    spans = _spans(span, k)
    axes = _check_axes(aff, axes)
    if frame not in _FRAMES:
        raise ModelError(f"frame must be one of {_FRAMES}, got {frame!r}")
    if isinstance(ranges, FramedRanges):
        if ranges.axes != axes:
            raise ModelError(f"ranges frame the axes {ranges.axes}, not {axes}")
        framing, entries = ranges, ranges.ranges
    else:
        entries = (None,) * k if ranges is None else tuple(ranges)
        if len(entries) != k:
            raise ModelError(f"ranges must have {k} (lo, hi) pairs or None, got {ranges!r}")
        framing = None
        if frame != "auto" and any(e is None for e in entries):
            framing = _frame(aff, axes, entries, frame, frame_margin, spans, None, _SEARCH_SPAN,
                             _FILL, robust_resolution, sigma_tol, workers)  # fmt: skip
    idx = [aff.index(a) for a in axes]
    rngs = framing.ranges if framing is not None else entries
    per_axis = zip(axes, rngs, res, spans, strict=True)
    vals, extents = zip(*(_axis_values(aff, a, r, n, sp) for a, r, n, sp in per_axis), strict=True)
    out = _evaluate(aff, idx, vals, workers)
    rob, sources = [], []
    for i, (a, e, sp) in enumerate(zip(axes, extents, spans, strict=True)):
        if framing is not None and framing.sources[i] != "explicit":
            rob.append(framing.robustness[i])
            sources.append(framing.sources[i])
        else:
            rob.append(_robustness(aff, a, e, robust_resolution, sp, sigma_tol, workers))
            sources.append("explicit" if entries[i] is not None else f"auto_range (span {sp:g})")
    return GainMap(
        axes=axes,
        values=tuple(vals),
        units=tuple(aff.gain_units[j] for j in idx),
        gain_names=aff.gain_names,
        gain_units=aff.gain_units,
        gains=np.array(aff.gains),
        robustness=tuple(rob),
        sigma_tol=float(sigma_tol),
        label=aff.label,
        range_sources=tuple(sources),
        framing=framing,
        **out,
    )


def gain_section(
    model,
    point=None,
    axes: tuple[str, str] = ("kpas", "kdas"),
    ranges: FramedRanges | Sequence[tuple[float, float] | None] | None = None,
    resolution: int | tuple[int, int] = 61,
    span: float | Sequence[float] = 2.0,
    *,
    frame: str = "certified",
    frame_margin: float = 0.25,
    robust_resolution: int = 1001,
    sigma_tol: float = 0.0,
    workers: int | None = 1,
) -> GainMap:
    """2-D cross-section of the gain space through the design's gains (Figure 2).

    By default the axes frame the certified region: each range comes from the
    region's edges along 1-D sweeps through the design point
    (:func:`framed_ranges` with ``which=frame``), so the region fills a
    legible share of the map and its edges are in view. For a second, wider map
    of the exactly stable region pass ``frame="stable"`` (or
    ``ranges=framed_ranges(..., which="stable")``); ``frame="auto"`` gives the
    gain-only rule of :func:`auto_range`.

    Parameters
    ----------
    model : GraspModel or AffineGains
        The grasp model (linearised once here), or an already split system.
    point : GraspPoint or None
        The grasp, an equilibrium; its gains are the design point. ``None`` when
        ``model`` is an :class:`AffineGains`.
    axes : (str, str)
        Any two gain names of the controller, e.g. ``("kpas", "kdas")``.
    ranges : FramedRanges or ((lo, hi) or None, (lo, hi) or None), optional
        Axis ranges [gain units]; ``None`` (the whole or an entry) picks one by
        ``frame``. A :class:`FramedRanges` is used as it is.
    resolution : int or (int, int)
        Grid points per axis, >= 2.
    span : float or (float, float)
        :func:`auto_range`'s half-width in units of the gain scale, for both
        axes or one per axis: the ranges with ``frame="auto"``, and the
        fall-backs of framing where an edge is not found.
    frame : {"certified", "stable", "auto"}
        How ranges that are not given are chosen.
    frame_margin : float
        Room beyond each found edge, in units of the region's extent [-] (see
        :func:`framed_ranges`).
    robust_resolution : int
        Samples per direction of the fine sweeps behind :attr:`GainMap.robustness`
        (on framed axes: the framing's sweeps over the search range, with as
        many samples again spaced geometrically).
    sigma_tol : float
        Exactly stable means ``σ > sigma_tol`` [1/s].
    workers : int or None
        Threads for the batched linear algebra (``None``: one per core).

    Returns
    -------
    GainMap
        Arrays of shape ``resolution``: axis 0 is ``axes[0]``;
        :attr:`GainMap.range_sources` says how each range was chosen.

    Raises
    ------
    codesign.errors.ModelError
        Unknown gain name, repeated axis, bad range, span, frame or resolution,
        no gains.
    """
    if isinstance(axes, str) or len(axes) != 2:
        raise ModelError(f"gain_section: axes must be two gain names, got {axes!r}")
    aff = _as_affine(model, point)
    return _gain_map(aff, tuple(axes), ranges, resolution, span, robust_resolution, sigma_tol,
                     workers, frame, frame_margin)  # fmt: skip


def gain_grid(
    model,
    point=None,
    resolution: int | Sequence[int] = 11,
    axes: Sequence[str] | None = None,
    ranges: FramedRanges | Sequence[tuple[float, float] | None] | None = None,
    span: float | Sequence[float] = 2.0,
    *,
    frame: str = "certified",
    frame_margin: float = 0.25,
    robust_resolution: int = 1001,
    sigma_tol: float = 0.0,
    workers: int | None = 1,
) -> GainMap:
    """Full N-D grid over ``axes`` (default: every gain, 4-D for the scalar structure).

    Parameters are those of :func:`gain_section`; ``axes`` may name any number
    of distinct gains. Framed ranges come from the 1-D edges of each axis (the
    fill check and crop apply to two axes only). At most 5·10⁶ grid points.

    Returns
    -------
    GainMap
        Arrays of shape ``(n_1, …, n_k)`` in the order of ``axes``.
    """
    aff = _as_affine(model, point)
    axes = tuple(aff.gain_names if axes is None else axes)
    if not axes:
        raise ModelError("gain_grid: axes must name at least one gain")
    res = _resolution(resolution, len(axes))
    if math.prod(res) > _MAX_POINTS:
        raise ModelError(f"gain_grid: {math.prod(res)} grid points exceed {_MAX_POINTS}")
    return _gain_map(aff, axes, ranges, res, span, robust_resolution, sigma_tol, workers, frame,
                     frame_margin)  # fmt: skip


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
            raise ModelError(f"quantity must be 'margin' or 'decay_rate', got {quantity!r}")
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
        raise ModelError(f"sweep: values must be a non-empty finite 1-D array, got {values!r}")
    out = _evaluate(aff, [j], [v], workers)
    return GainSweep(gain, aff.gain_units[j], v, float(aff.gains[j]), **out)
