"""Stability-region maps: the criterion and the exact decay rate over the gain space.

docs/theory/codesign.rst (the whole-arm paper §7, Figure 2). The PD gains enter the linearised grasp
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
  the certified and the exactly stable regions (:class:`Robustness`); its axes
  frame the certified region by default;
- :func:`framed_ranges`: those axis ranges (:class:`FramedRanges`), from the
  regions' edges along 1-D sweeps through the design point, certified or
  exactly stable (for a second, wider map);
- :func:`gain_grid`: the same on an N-D grid (all gains by default);
- :func:`sweep`: one gain swept, margin and decay rate (:class:`GainSweep`);
- :func:`robustness`: edge distances along one gain from a fine 1-D sweep (not a
  bisection: the exact boundary is not monotone, docs/theory/stability.rst);
- :func:`stable_arcs` and :func:`stable_regions`: contiguous feasible *regions*
  of a periodic 1-D or 2-D mask over contact positions (Bloss, 1993), not isolated
  points.

Every gain map evaluates, per grid point, the criterion margin ``m``, whether
it certifies, ``α, β, γ, δ`` and the exact decay rate ``σ = −max Re λ(A)``.

Import convention::

    import codesign as cds
    from codesign.maps import framed_ranges, gain_section

    gmap = gain_section(model, point, axes=("kpas", "kdas"), resolution=101)
    gmap.certified.mean(), gmap.robustness[0].certified.down, gmap.range_sources
    wide = gain_section(model, point, ranges=framed_ranges(model, point, which="stable"))
"""

from codesign.maps._framed import framed_section
from codesign.maps._framing import FramedRanges, framed_ranges
from codesign.maps._gains import (
    AffineGains,
    affine_gains,
    auto_range,
    gain_units,
    search_range,
)
from codesign.maps._regions import (
    Arc,
    Region,
    RegionMap,
    stable_arcs,
    stable_regions,
)
from codesign.maps._robustness import EdgeDistance, Robustness, robustness
from codesign.maps._sections import (
    GainMap,
    GainSweep,
    gain_grid,
    gain_section,
    sweep,
)

__all__ = [
    "AffineGains",
    "Arc",
    "EdgeDistance",
    "FramedRanges",
    "GainMap",
    "GainSweep",
    "Region",
    "RegionMap",
    "Robustness",
    "affine_gains",
    "auto_range",
    "framed_ranges",
    "framed_section",
    "gain_grid",
    "gain_section",
    "gain_units",
    "robustness",
    "search_range",
    "stable_arcs",
    "stable_regions",
    "sweep",
]
