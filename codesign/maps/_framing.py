"""Framing of gain maps: axis ranges from the certified or exactly stable region's edges
(private; re-exported by :mod:`codesign.maps`).

Import convention::

    import codesign as cds
    from codesign.maps import framed_ranges
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from codesign.errors import ModelError
from codesign.maps._gains import (
    AffineGains,
    _as_affine,
    _check_range,
    _evaluate,
    _spans,
    auto_range,
    search_range,
)
from codesign.maps._robustness import (
    Robustness,
    _line_robustness,
)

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
_BOUND_MARGIN = 0.1
"""Default room a framed range may have beyond the gain bounds, in units of their width."""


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
    bounds : tuple of (float, float) or None
        Per axis, the gain bounds the range is held to (``±inf`` for an
        open end) [``units``]; ``None`` where none were given (and ``()`` when
        no bounds were given at all).
    clipped : tuple of bool
        Per axis: an end of the range was set to ``bound_margin`` beyond a
        bound it reached.
    bound_margin : float
        How far past a bound it reached a clipped range ends, as a fraction
        of the bounds' width [-].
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
    bounds: tuple[tuple[float, float] | None, ...] = ()
    clipped: tuple[bool, ...] = ()
    bound_margin: float = _BOUND_MARGIN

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


def _check_bounds(name: str, b: Any) -> tuple[float, float] | None:
    """A gain's ``(lo, hi)`` bounds (``±inf`` allowed, ``lo < hi``), or None."""
    if b is None:
        return None
    try:
        lo, hi = (float(x) for x in b)
    except (TypeError, ValueError):
        raise ModelError(f"bounds of gain {name!r} must be a (lo, hi) pair, got {b!r}") from None
    if math.isnan(lo) or math.isnan(hi) or not lo < hi:
        raise ModelError(f"bounds of gain {name!r} must have lo < hi, got {b!r}")
    return lo, hi


def _clip(rng: tuple[float, float], bounds: tuple[float, float], v: float, room: float
          ) -> tuple[float, float]:  # fmt: skip
    """``rng`` with each end that reaches a finite bound put ``room`` × the bounds' width past it.

    An end inside the bounds is kept; the result keeps ``v``. With an open end
    the room is measured on the range's own width instead.
    """
    b_lo, b_hi = bounds
    width = b_hi - b_lo if math.isfinite(b_hi - b_lo) else rng[1] - rng[0]
    lo = b_lo - room * width if math.isfinite(b_lo) and rng[0] <= b_lo else rng[0]
    hi = b_hi + room * width if math.isfinite(b_hi) and rng[1] >= b_hi else rng[1]
    lo, hi = min(lo, v), max(hi, v)
    return (lo, hi) if lo < hi else rng


def _fill(aff, idx, rngs, region, sigma_tol, workers) -> float:
    """Fraction of a ``_PROBE``-point grid over ``rngs`` inside ``region``."""
    out, _ = _evaluate(aff, idx, [np.linspace(lo, hi, _PROBE) for lo, hi in rngs], workers)
    mask = out.certified if region == "certified" else out.decay_rate > sigma_tol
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
           sigma_tol, workers, bounds=None,
           bound_margin=_BOUND_MARGIN) -> FramedRanges:  # fmt: skip
    """:func:`framed_ranges` with explicit ranges kept on the axes where ``explicit`` has one."""
    k = len(axes)
    bounds = _axis_bounds(axes, bounds)
    if isinstance(bound_margin, bool) or not (
        isinstance(bound_margin, int | float) and math.isfinite(bound_margin) and bound_margin >= 0
    ):
        raise ModelError(f"bound_margin must be a finite number >= 0, got {bound_margin!r}")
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
    ranges, sources, fallback, clipped = [], [], [], []
    for a, rob, sp, ex, b in zip(axes, robs, spans, explicit, bounds or (None,) * k, strict=True):
        cut = False
        if ex is not None:
            rng, text, fb = _check_range(a, ex), "explicit", False
        else:
            rng, text, fb = _frame_axis(aff, rob, region, float(margin), sp)
            if region != which:
                text = f"the design is not {which}: {text}"
            if b is not None:
                new = _clip(rng, b, rob.value, float(bound_margin))
                cut = new != rng
                if cut:
                    rng = new
                    text += (f"; set to end {bound_margin:.0%} of their width beyond the "
                             f"gain bounds [{_fmt(b[0])}, {_fmt(b[1])}] where it reaches "
                             "them")  # fmt: skip
        ranges.append(rng)
        sources.append(text)
        fallback.append(fb)
        clipped.append(cut)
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
        bounds=bounds,
        clipped=tuple(clipped),
        bound_margin=float(bound_margin),
    )


def _axis_bounds(axes, bounds) -> tuple[tuple[float, float] | None, ...]:
    """Checked per-axis gain bounds (``()`` for none)."""
    if bounds is None:
        return ()
    if isinstance(bounds, str) or len(bounds) != len(axes):
        raise ModelError(f"bounds must have {len(axes)} (lo, hi) pairs or None, got {bounds!r}")
    return tuple(_check_bounds(a, b) for a, b in zip(axes, bounds, strict=True))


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
    bounds: Sequence[tuple[float, float] | None] | None = None,
    bound_margin: float = _BOUND_MARGIN,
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

    With gain ``bounds`` (e.g. the study's), each end of a range that reaches
    a finite bound or runs past it is then set to ``bound_margin`` times the
    bounds' width beyond that bound; ends inside the bounds are kept. So a
    frame never dwarfs the design space, and a region that runs on past a
    bound shows where the bound cuts it, with a modest strip beyond.
    :attr:`FramedRanges.clipped` and the sources say where this happened.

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
    bounds : sequence of (lo, hi) or None, optional
        Per axis, the gain bounds to hold the range to [gain units]; ``±inf``
        for an open end, ``None`` entries (or ``None``, default) for none.
    bound_margin : float
        How far an end that reaches a bound is put past it, in units of the
        bounds' width [-], >= 0 (with an open end: of the range's width).

    Returns
    -------
    FramedRanges
        ``ranges`` in the gains' units (``N*m/rad`` for ``kp…`` of revolute
        joints, ``N*m*s/rad`` for ``kd…``; see :func:`gain_units`).

    Raises
    ------
    codesign.errors.ModelError
        Unknown or repeated gain, bad ``which``, ``margin``, ``fill``, span,
        search range, bounds or ``bound_margin``.
    """
    aff = _as_affine(model, point)
    axes = _check_axes(aff, axes)
    k = len(axes)
    return _frame(aff, axes, (None,) * k, which, margin, _spans(span, k), search, search_span,
                  fill, resolution, sigma_tol, workers, bounds, bound_margin)  # fmt: skip
