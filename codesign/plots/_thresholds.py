"""Stability thresholds of the trapezoid grasp against its aspect ratio (private;
re-exported by :mod:`codesign.plots`).

The curves are computed by :func:`codesign.app.thresholds.threshold_curves`;
this module only draws them.

Import convention::

    from codesign.plots import plot_threshold_curves
"""

from __future__ import annotations

import matplotlib
import numpy as np
from matplotlib.figure import Figure

from codesign.errors import ArgumentError
from codesign.plots._common import _figure

__all__ = ["plot_threshold_curves"]

_CURVES = ("aspect_ratios", "contact_heights", "exact_threshold_deg",
           "criterion_threshold_deg", "friction_angle_deg")  # fmt: skip


def plot_threshold_curves(curves, ax=None, *, reference_deg: float | None = None) -> Figure:
    """Exact and criterion thresholds against the aspect ratio, one colour per contact height.

    Solid lines with dots: the exact (eigenvalue) thresholds; dotted lines with
    crosses: the criterion thresholds; a gap is a geometry that stays stable
    (certified) over the whole φ grid. The angle axis is logarithmic, because the
    criterion thresholds are thousands of times smaller than the exact ones. A
    published threshold (``reference_deg``) is drawn dashed as a reference.

    Parameters
    ----------
    curves : codesign.app.thresholds.ThresholdCurves
        The thresholds (``aspect_ratios`` [-], ``contact_heights`` [-],
        ``exact_threshold_deg`` and ``criterion_threshold_deg`` [deg] per aspect
        ratio and height, ``friction_angle_deg`` [deg]).
    ax : matplotlib.axes.Axes, optional
        Axes to draw in; a new figure if None.
    reference_deg : float, optional
        A published threshold to compare with [deg] (the natural-compliance paper's 12.68°).

    Returns
    -------
    matplotlib.figure.Figure
    """
    missing = [name for name in _CURVES if not hasattr(curves, name)]
    if missing:
        raise ArgumentError(
            f"plot_threshold_curves: curves must be ThresholdCurves, got {type(curves).__name__} "
            f"without {', '.join(missing)}"
        )
    fig, ax = _figure(ax, figsize=(6.4, 4.2))
    heights = np.asarray(curves.contact_heights)
    colors = matplotlib.colormaps["viridis"](np.linspace(0.0, 0.85, heights.size))
    x = curves.aspect_ratios
    for h, (s, color) in enumerate(zip(heights, colors, strict=True)):
        ax.plot(x, curves.exact_threshold_deg[:, h], "o-", color=color,
                label=f"exact, contact at {s:.2f} h")  # fmt: skip
        ax.plot(x, curves.criterion_threshold_deg[:, h], "x:", color=color,
                label=f"criterion, contact at {s:.2f} h")  # fmt: skip
    if reference_deg is not None:
        ax.axhline(reference_deg, color="0.3", linestyle="--",
                   label="the natural-compliance paper (not reproducible)")  # fmt: skip
    ax.axhline(curves.friction_angle_deg, color="0.6", linestyle="-.", label="friction cone atan μ")
    ax.set_yscale("log")
    ax.set_xlabel("aspect ratio height / bottom width [-]")
    ax.set_ylabel("threshold force angle φ [deg]")
    ax.set_title("Trapezoid grasp: stability thresholds in φ")
    ax.legend(fontsize="small")
    return fig
