"""Figures for reports: stability maps, grasps, sweeps, grasp regions and coverage.

Every function takes ``ax=None`` and returns the :class:`matplotlib.figure.Figure`
it drew on: with ``ax=None`` it makes a new figure (a plain ``Figure`` with
constrained layout, not registered with pyplot, so nothing accumulates in
batch runs), otherwise it draws on ``ax`` and returns ``ax.figure``. Nothing
here touches ``rcParams``. Figures print in grey: regions are told apart by fill
grey levels and hatching, lines by style, and colour maps are ``viridis`` or
``Greys`` (monotone in lightness).

- :func:`plot_simulation`: a stored simulation's peak envelopes against the eigenvalues;
- :func:`plot_gain_section`: a :class:`codesign.maps.GainMap` section, Figure-2
  style (certified region filled, exactly stable region hatched and outlined at
  ``σ = 0``, design point and its distances to the certified edges, the gain
  bounds dashed; or ``colour="margin" | "decay"``: the margin or decay rate as an
  image under the outlines);
- :func:`plot_grasp`: object, links, joints, pads, contact forces, friction
  cones and approach directions, to scale;
- :func:`plot_sweep`: margin and decay rate along a gain (:class:`codesign.maps.GainSweep`);
- :func:`plot_regions`: a grasp-region map over two contact positions;
- :func:`plot_coverage`: coverage of a 1-D or 2-D grid of dimension cells;
- :func:`plot_served`: each object's margin and decay rate with the one refined gripper;
- :func:`plot_threshold_curves`: the trapezoid grasp's stability thresholds.

One unit formatting for every label and title: :func:`unit_text`.

Import convention::

    import codesign as cds
    from codesign.plots import plot_gain_section

    fig = plot_gain_section(gmap)
    fig.savefig("section.png", dpi=150)
"""

from __future__ import annotations

from codesign.plots._common import unit_text
from codesign.plots._grasp import plot_grasp
from codesign.plots._maps import plot_gain_section, plot_sweep
from codesign.plots._regions import plot_coverage, plot_regions, plot_simulation
from codesign.plots._served import plot_served
from codesign.plots._thresholds import plot_threshold_curves

__all__ = [
    "plot_coverage",
    "plot_gain_section",
    "plot_grasp",
    "plot_regions",
    "plot_served",
    "plot_simulation",
    "plot_sweep",
    "plot_threshold_curves",
    "unit_text",
]
