"""Robustness of a design along one gain: its distances to the certified and stable edges
(private; re-exported by :mod:`codesign.maps`).

Import convention::

    import codesign as cds
    from codesign.maps import robustness
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from codesign.maps._gains import (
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
    not monotone, docs/theory/stability.rst) and takes the *first* edge met; its position is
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
    r, _ = _evaluate(aff, [j], [np.concatenate([down_v, up_v])], workers)
    m, s = r.margin, r.decay_rate - sigma_tol
    cert, stab = r.certified, s > 0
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
    r, _ = _evaluate(aff, [j], [np.concatenate(sides)], workers)
    cut = sides[0].size
    edges = {}
    for region in ("certified", "stable"):
        f = r.margin if region == "certified" else r.decay_rate - sigma_tol
        inside = r.certified if region == "certified" else f > 0
        dist = []
        for vals, part in ((sides[0], slice(0, cut)), (sides[1], slice(cut, None))):
            d = _first_edge(vals, f[part], inside[part])
            if math.isfinite(d) and d > 0:  # sweep the bracket again
                k = int(np.flatnonzero(~inside[part])[0])
                fine = np.linspace(vals[k - 1], vals[k], res)
                rf, _ = _evaluate(aff, [j], [fine], workers)
                ff = rf.margin if region == "certified" else rf.decay_rate - sigma_tol
                fi = rf.certified if region == "certified" else ff > 0
                d = abs(vals[k - 1] - v) + _first_edge(fine, ff, fi)
            dist.append(float(d))
        edges[region] = _edge_distance_from(v, bool(inside[0]), *dist)
    n = max(s.size for s in sides)
    return Robustness(gain, v, aff.gain_units[j], (lo, hi), n, edges["certified"], edges["stable"])
