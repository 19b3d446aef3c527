"""Contiguous stable arcs and connected regions of periodic masks over contact
positions (Bloss, 1993; private; re-exported by :mod:`codesign.maps`).

Import convention::

    import codesign as cds
    from codesign.maps import stable_arcs, stable_regions
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from codesign.errors import ModelError

# ---------------------------------------------------------------------------
# grasp regions on the boundary (Bloss, 1993)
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
        raise ModelError(f"stable_arcs: feasible_mask must be boolean, got dtype {mask.dtype}")
    if mask.shape != s.shape or s.size == 0:
        raise ModelError(f"stable_arcs: s {s.shape} and mask {mask.shape} must match, non-empty")
    if not (np.all(np.isfinite(s)) and s[0] >= 0 and s[-1] < 1 and np.all(np.diff(s) > 0)):
        raise ModelError("stable_arcs: s must be strictly increasing in [0, 1)")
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
        raise ModelError(
            f"stable_regions: mask2d must be a non-empty 2-D boolean array, got "
            f"{mask.dtype} {mask.shape}"
        )
    if connectivity not in (1, 2):
        raise ModelError(f"stable_regions: connectivity must be 1 or 2, got {connectivity!r}")
    periodic = (bool(periodic[0]), bool(periodic[1]))
    import scipy.ndimage  # imported here: only a region map needs it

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
