"""Gain maps: sections, N-D grids, sweeps and robustness, with their result types
(private; re-exported by :mod:`codesign.maps`).

Import convention::

    import codesign as cds
    from codesign.maps import gain_section, sweep
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from codesign._util import reads_through
from codesign.errors import ModelError
from codesign.maps._framing import (
    _BOUND_MARGIN,
    _FILL,
    _SEARCH_SPAN,
    FramedRanges,
    _axis_bounds,
    _check_axes,
    _frame,
)
from codesign.maps._gains import (
    _FIELDS,
    _MAX_POINTS,
    _as_affine,
    _axis_values,
    _evaluate,
    _resolution,
    _spans,
)
from codesign.maps._robustness import (
    Robustness,
    _robustness,
)
from codesign.stability import StabilityRecord


@reads_through("stability", StabilityRecord)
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
    stability : codesign.stability.StabilityRecord
        Arrays of the grid shape, read through as attributes: the criterion
        ``margin`` [-] (``-inf`` where α ≤ 0 or β ≤ 0); ``certified`` (bool),
        the criterion certifies stability soundly: its float64 verdict
        (:attr:`codesign.stability.Criterion.verdict`) on the point's system is
        ``"certified"`` — ``m > 0`` for the exact quantities despite rounding;
        the exact ``decay_rate`` ``σ = −max Re λ(A)`` [1/s]; the criterion
        quantities ``alpha``, ``beta``, ``gamma``, ``delta`` [1/s², 1/s, 1/s², 1/s].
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
    indeterminate : ndarray of bool (grid shape) or None
        Points whose verdict is ``"indeterminate"``: float64 cannot tell whether
        the criterion holds (rounding bounds straddle 0). They are not
        ``certified``; a results file records their count as the map's attribute
        ``indeterminate_points``. None for a map rebuilt from a file.
    bounds : tuple of (float, float) or None
        Per axis, the gain bounds of the design space (e.g. the study's)
        [``units``], ``±inf`` for an open end, ``None`` where unknown; ``()``
        when none were given. A framed range that reaches a bound ends a
        modest margin past it (:func:`framed_ranges`); explicit and
        ``"auto"`` ranges are kept as they are.
    """

    axes: tuple[str, ...]
    values: tuple[np.ndarray, ...]
    units: tuple[str, ...]
    gain_names: tuple[str, ...]
    gain_units: tuple[str, ...]
    gains: np.ndarray
    stability: StabilityRecord
    robustness: tuple[Robustness, ...]
    sigma_tol: float = 0.0
    label: str = ""
    range_sources: tuple[str, ...] = ()
    framing: FramedRanges | None = None
    indeterminate: np.ndarray | None = None
    bounds: tuple[tuple[float, float] | None, ...] = ()

    def __post_init__(self) -> None:
        self.gains.flags.writeable = False
        for name in _FIELDS:
            getattr(self.stability, name).flags.writeable = False
        if self.indeterminate is not None:
            self.indeterminate.flags.writeable = False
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

    def to_dataset(self):
        """The map as an ``xarray.Dataset``, for the results file (``/maps/<name>``).

        The axes are dimension coordinates named after the gains, each with its
        ``units`` attribute; the fields of :attr:`stability` are data variables
        on them (with ``units``); scalars and strings are the dataset's ``attrs``.

        Returns
        -------
        xarray.Dataset
        """
        import xarray as xr

        dims = tuple(self.axes)
        coords = {
            a: (a, v, {"units": u})
            for a, v, u in zip(self.axes, self.values, self.units, strict=True)
        }
        units = StabilityRecord.units()
        data = {f: (dims, getattr(self.stability, f), {"units": units[f]}) for f in _FIELDS}
        attrs: dict[str, Any] = {
            "axes": list(self.axes),
            "gain_names": list(self.gain_names),
            "gain_units": list(self.gain_units),
            "gains": np.array(self.gains),
            "sigma_tol": self.sigma_tol,
            "label": self.label,
        }
        if self.indeterminate is not None:
            attrs["indeterminate_points"] = int(np.count_nonzero(self.indeterminate))
        for r in self.robustness:
            for region in ("certified", "stable"):
                e = getattr(r, region)
                for key in ("inside", "down", "up", "down_relative", "up_relative"):
                    attrs[f"robustness_{r.gain}_{region}_{key}"] = getattr(e, key)
            attrs[f"robustness_{r.gain}_extent"] = np.array(r.extent)
        for a, text in zip(self.axes, self.range_sources, strict=False):
            attrs[f"range_source_{a}"] = text
        for a, b in zip(self.axes, self.bounds, strict=False):
            if b is not None:
                attrs[f"gain_bounds_{a}"] = np.array(b, dtype=float)
        if self.framing is not None:
            f = self.framing
            attrs["frame_region"] = f.region
            attrs["frame_which"] = f.which
            attrs["frame_fill"] = f.fill
            attrs["frame_margin"] = f.margin
            for a, fb, c in zip(f.axes, f.fallback, f.crop, strict=True):
                attrs[f"range_fallback_{a}"] = fb
                attrs[f"range_crop_{a}"] = c
            for a, cut in zip(f.axes, f.clipped, strict=False):
                attrs[f"range_clipped_{a}"] = cut
        return xr.Dataset(data, coords=coords, attrs=attrs)


_FRAMES = ("certified", "stable", "auto")


def _gain_map(aff, axes, ranges, resolution, span, robust_resolution, sigma_tol, workers,
              frame, frame_margin, bounds=None):  # fmt: skip
    k = len(axes)
    res = _resolution(resolution, k)
    spans = _spans(span, k)
    axes = _check_axes(aff, axes)
    bounds = _axis_bounds(axes, bounds)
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
                             _FILL, robust_resolution, sigma_tol, workers, bounds or None,
                             _BOUND_MARGIN)  # fmt: skip
    if not bounds and framing is not None:
        bounds = framing.bounds
    idx = [aff.index(a) for a in axes]
    rngs = framing.ranges if framing is not None else entries
    per_axis = zip(axes, rngs, res, spans, strict=True)
    vals, extents = zip(*(_axis_values(aff, a, r, n, sp) for a, r, n, sp in per_axis), strict=True)
    stability, indeterminate = _evaluate(aff, idx, vals, workers)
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
        bounds=bounds,
        stability=stability,
        indeterminate=indeterminate,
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
    bounds: Sequence[tuple[float, float] | None] | None = None,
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
    bounds : ((lo, hi) or None, (lo, hi) or None), optional
        The gain bounds of the axes [gain units] (``±inf`` for an open end):
        a framed range that reaches one ends 10 % of their width past it
        (:func:`framed_ranges`), and the map records them
        (:attr:`GainMap.bounds`) for the figure to draw. A
        :class:`FramedRanges` passed as ``ranges`` brings its own.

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
                     workers, frame, frame_margin, bounds)  # fmt: skip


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
    bounds: Sequence[tuple[float, float] | None] | None = None,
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
                     frame_margin, bounds)  # fmt: skip


@reads_through("stability", StabilityRecord)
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
    stability : codesign.stability.StabilityRecord
        Arrays (N,) as in :class:`GainMap` (``margin``, ``certified``,
        ``decay_rate``, ``alpha`` … ``delta`` read through).
    indeterminate : ndarray of bool (N,)
        As in :class:`GainMap`.
    """

    gain: str
    unit: str
    values: np.ndarray
    design_value: float
    stability: StabilityRecord
    indeterminate: np.ndarray

    def __post_init__(self) -> None:
        for name in ("values", "indeterminate"):
            getattr(self, name).flags.writeable = False
        for name in _FIELDS:
            getattr(self.stability, name).flags.writeable = False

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
    stability, indeterminate = _evaluate(aff, [j], [v], workers)
    return GainSweep(gain, aff.gain_units[j], v, float(aff.gains[j]), stability, indeterminate)
