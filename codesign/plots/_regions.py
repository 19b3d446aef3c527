"""Simulations, grasp regions and coverage (private; re-exported by :mod:`codesign.plots`).

Import convention::

    from codesign.plots import ...
"""

from __future__ import annotations

import math
import textwrap

import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Rectangle

from codesign.errors import ArgumentError
from codesign.maps import stable_regions
from codesign.plots._common import (
    _figure,
)

# ---------------------------------------------------------------------------
# (d) grasp regions
# ---------------------------------------------------------------------------


def _cell_bounds(c: np.ndarray) -> np.ndarray:
    """Cell edges around cell centres ``c`` (half-way between neighbours)."""
    if c.size == 1:
        return np.array([c[0] - 0.5, c[0] + 0.5])
    mid = 0.5 * (c[1:] + c[:-1])
    return np.concatenate([[2 * c[0] - mid[0]], mid, [2 * c[-1] - mid[-1]]])


def _cell_edges(x: np.ndarray, y: np.ndarray, mask: np.ndarray) -> LineCollection:
    """Segments on the cell boundaries between ``mask`` and not ``mask`` (staircase outline)."""
    bx, by = _cell_bounds(x), _cell_bounds(y)
    segments = []
    for i, j in np.argwhere(mask[1:, :] != mask[:-1, :]):  # between columns i and i+1
        segments.append([(bx[i + 1], by[j]), (bx[i + 1], by[j + 1])])
    for i, j in np.argwhere(mask[:, 1:] != mask[:, :-1]):  # between rows j and j+1
        segments.append([(bx[i], by[j + 1]), (bx[i + 1], by[j + 1])])
    return LineCollection(segments, colors="k", linewidths=1.2, label="_region edge")


_LABEL_PT = 14.0
"""Approximate diameter of a region number's circle [pt] (``fontsize="small"``)."""


def _cell_size_pt(ax, n1: int, n2: int) -> float:
    """The smaller side of one grid cell on the page [pt], at the axes' current size."""
    box = ax.get_window_extent()
    scale = 72.0 / ax.figure.dpi
    return min(box.width / n1, box.height / n2) * scale


def plot_simulation(t, deviation, names, rate: float, predicted_rate: float, verdict: str = "",
                    ax=None, *, period: float | None = None, note: str = "") -> Figure:  # fmt: skip
    """A nonlinear simulation's decay: each coordinate's peak envelope and the two rates.

    Each coordinate's deviation from the equilibrium is divided by its largest
    magnitude (so metres and radians share one axis) and drawn as its peak
    envelope on a log scale: the largest ``|deviation|`` of each window of half a
    ``period`` (at least 10 samples; at most 60 windows), one marker per
    window (a hollow marker per coordinate, larger for earlier ones so that
    coinciding envelopes stay visible), so an oscillation too fast for the
    axis is not drawn as a solid band. The eigenvalues' ``exp(−σ t)`` is a wide
    translucent line and the fitted ``exp(−rate t)`` a thin dashed line, both
    over the envelopes, so all stay visible where they agree: a grasp that
    decays as predicted has envelopes parallel to them. A coordinate whose
    largest deviation is below 1e-3 of that of the coordinate of the same unit
    that moves most is not drawn (named under the title).

    Parameters
    ----------
    t : array_like (samples,)
        Times [s].
    deviation : array_like (samples, n)
        ``q(t) − q*`` per coordinate [m or rad].
    names : sequence of str
        Coordinate names, with units.
    rate, predicted_rate : float
        Fitted and eigenvalue decay rates [1/s] (NaN: not drawn).
    verdict : str
        The simulation's verdict, for the title.
    ax : matplotlib.axes.Axes, optional
    period : float, optional
        Period of the dominant oscillation [s] (that of the least-damped mode), for
        the envelope's windows; without it the windows are 10 samples.
    note : str
        A line under the title, e.g. why the verdict is ``inconclusive``.

    Returns
    -------
    matplotlib.figure.Figure
    """
    t = np.asarray(t, dtype=float).reshape(-1)
    dev = np.asarray(deviation, dtype=float).reshape(t.size, -1)
    if dev.shape[1] != len(names) or t.size < 2:
        raise ArgumentError(f"plot_simulation: need (samples, {len(names)}) deviations over >= 2"
                            f" times, got {dev.shape} over {t.size}")  # fmt: skip
    fig, ax = _figure(ax)
    scale = np.max(np.abs(dev), axis=0)
    floor = 1e-12
    window = _envelope_window(t, period)
    lowest = 1.0
    quiet = _quiet(names, scale)
    for j, name in enumerate(names):
        if scale[j] > 0 and j not in quiet:
            tt, yy = _peaks(t, np.maximum(np.abs(dev[:, j]) / scale[j], floor), window)
            # hollow markers, larger for earlier coordinates: coinciding envelopes stay visible
            ax.semilogy(tt, yy, "-", marker=_MARKERS[j % len(_MARKERS)], mfc="none",
                        ms=3 + 2 * (len(names) - 1 - j), lw=0.9, label=name)  # fmt: skip
            lowest = min(lowest, float(np.min(yy)))
    for r, kw, label in ((predicted_rate, dict(color="0.45", lw=7.0, alpha=0.4, zorder=3),
                          "eigenvalues: exp(−σ t)"),
                         (rate, dict(color="k", ls="--", lw=1.2, zorder=4),
                          "fitted: exp(−rate t)")):  # fmt: skip
        if math.isfinite(r):
            anchor = t[0] if r >= 0 else t[-1]  # the line is 1 where the envelope peaks
            line = np.exp(-r * (t - anchor))
            ax.semilogy(t, line, label=f"{label}, {r:.4g} 1/s", **kw)
            lowest = min(lowest, float(np.min(line)))
    ax.set_ylim(max(floor, 0.3 * lowest), 2.0)
    ax.set_xlim(t[0], t[-1])
    ax.set_xlabel("t [s]")
    ax.set_ylabel("peak |q − q*| / max |q − q*| [-]")
    title = f"nonlinear simulation: {verdict}" if verdict else "nonlinear simulation"
    if quiet:
        left_out = "; ".join(f"{names[j]} ({r:.1g} of {names[k]})" for j, (k, r) in quiet.items())
        note = f"{note} — not drawn, barely moved: {left_out}" if note else (
            f"not drawn, barely moved: {left_out}")  # fmt: skip
    if note:
        title += "\n" + textwrap.fill(note, 80)
    ax.set_title(title, fontsize="medium" if not note else "small")
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize="small")
    return fig


def _quiet(names, scale) -> dict[int, tuple[int, float]]:
    """Coordinates that barely move: ``{j: (k, scale_j / scale_k)}`` for a ratio < 1e-3.

    ``k`` is the coordinate of the same unit (the ``[...]`` of its name) that moves
    most; normalised by its own largest deviation, such a coordinate would draw its
    round-off or second-order motion as if it mattered.
    """
    units = [n[n.rfind("[") :] if "[" in n else "" for n in names]
    out = {}
    for j, u in enumerate(units):
        same = [k for k, v in enumerate(units) if v == u]
        k = max(same, key=lambda i: scale[i])
        if scale[k] > 0 and scale[j] < 1e-3 * scale[k]:
            out[j] = (k, float(scale[j] / scale[k]))
    return out


_MARKERS = ("o", "s", "^", "v", "D", "x", "+", "*")  # one per coordinate: apart in grey print


def _envelope_window(t: np.ndarray, period: float | None) -> int:
    """Samples per envelope window: half a period, at least 10 and ``len(t)/60``."""
    dt = (t[-1] - t[0]) / max(t.size - 1, 1)
    half = 0.5 * period / dt if period is not None and math.isfinite(period) and dt > 0 else 0
    return int(max(10, math.ceil(half) if half > 0 else 0, math.ceil(t.size / 60)))


def _peaks(t: np.ndarray, y: np.ndarray, window: int) -> tuple[np.ndarray, np.ndarray]:
    """``(t, y)`` at the largest ``y`` of each window of ``window`` samples."""
    idx = [start + int(np.argmax(y[start : start + window]))
           for start in range(0, y.size, window)]  # fmt: skip
    return t[idx], y[idx]


def plot_regions(
    s1,
    s2,
    mask_or_margin,
    ax=None,
    *,
    labels: tuple[str, str] = ("s₁: pad 1", "s₂: pad 2"),
    periodic: tuple[bool, bool] = (True, True),
    title: str | None = None,
    marks=(),
) -> Figure:
    """Grasp-region map over two contact positions (k = 2), regions numbered.

    Each region's number sits on its most interior cell. A region too thin for
    the number's circle (its most interior cell is closer to the region's edge
    than the circle's diameter, e.g. a single cell) is numbered beside it
    instead, with a leader line to that cell, and a single-cell region is also
    outlined, so the circle never hides a region. The legend sits to the right
    of the axes, clear of the title and of the map.

    Parameters
    ----------
    s1, s2 : array_like (n1,), (n2,)
        Arc-length fractions of the grid [-].
    mask_or_margin : array_like (n1, n2)
        Boolean feasibility, or the best margin per cell (``nan``/``-inf`` where
        infeasible); with a margin the regions are the cells with ``m > 0``.
    ax : matplotlib.axes.Axes, optional
    labels : (str, str)
        Axis names; "[arc-length fraction]" is appended.
    periodic : (bool, bool)
        Passed to :func:`codesign.maps.stable_regions`.
    title : str, optional
        Axes title.
    marks : sequence of (float, float, str)
        Grasps to mark, ``(s1, s2, label)``: e.g. a design's own grasp (a hollow
        red star each, one legend entry per label).

    Returns
    -------
    matplotlib.figure.Figure
    """
    s1, s2 = np.asarray(s1, dtype=float), np.asarray(s2, dtype=float)
    z = np.asarray(mask_or_margin)
    if z.shape != (s1.size, s2.size):
        raise ArgumentError(
            f"plot_regions: mask_or_margin must be {(s1.size, s2.size)}, got {z.shape}"
        )
    own = ax is None
    fig, ax = _figure(ax, figsize=(7.4, 5.2))
    if own:
        ax.set_anchor("W")  # the equal-aspect box shrinks to the left, leaving the legend room
    if z.dtype == bool:
        mask = z
        ax.pcolormesh(
            s1, s2, mask.T.astype(float), cmap="Greys", vmin=0, vmax=1.8, shading="nearest"
        )
        handles = [Patch(facecolor=(0.55, 0.55, 0.55), label="feasible")]
    else:
        margin = np.where(np.isfinite(z.astype(float)), z.astype(float), np.nan)
        mask = np.nan_to_num(margin, nan=-1.0) > 0
        mesh = ax.pcolormesh(
            s1, s2, np.ma.masked_invalid(margin).T, cmap="viridis", shading="nearest"
        )
        fig.colorbar(
            mesh, ax=ax, label="best criterion margin m [-]", location="bottom", shrink=0.8
        )
        handles = [Patch(facecolor="white", edgecolor="0.5", label="infeasible (blank)")]
    regions = stable_regions(mask, periodic=periodic)
    if mask.any() and not mask.all():
        ax.add_collection(_cell_edges(s1, s2, mask))
        label = "region edge" if z.dtype == bool else "region edge (m > 0)"
        handles.append(Line2D([], [], color="k", lw=1.2, label=label))
    ax.set_xlim(*_cell_bounds(s1)[[0, -1]])
    ax.set_ylim(*_cell_bounds(s2)[[0, -1]])
    ax.set_aspect("equal", adjustable="box")
    cell_pt = _cell_size_pt(ax, s1.size, s2.size)
    bx, by = _cell_bounds(s1), _cell_bounds(s2)
    circle = {"boxstyle": "circle,pad=0.2", "fc": "white", "ec": "k", "lw": 0.6}
    beside = outlined = False
    for r in regions.regions:
        i, j = r.interior_cell
        if r.interior_depth * cell_pt >= _LABEL_PT:
            ax.text(s1[i], s2[j], str(r.label), ha="center", va="center", fontsize="small",
                    bbox=circle)  # fmt: skip
            continue
        # beside the region, towards the middle of the axes, with a leader line
        dx = 1.0 if s1[i] <= 0.5 * (bx[0] + bx[-1]) else -1.0
        dy = 1.0 if s2[j] <= 0.5 * (by[0] + by[-1]) else -1.0
        off = max(1.5 * _LABEL_PT, 1.5 * cell_pt)
        ax.annotate(
            str(r.label),
            xy=(s1[i], s2[j]),
            xytext=(dx * off, dy * off),
            textcoords="offset points",
            ha="center",
            va="center",
            fontsize="small",
            bbox=circle,
            arrowprops={"arrowstyle": "-", "color": "k", "lw": 0.8, "shrinkA": 0, "shrinkB": 0},
        )
        beside = True
        if r.size == 1:
            w, h = bx[i + 1] - bx[i], by[j + 1] - by[j]
            cell = Rectangle((bx[i], by[j]), w, h, fill=False, ec="k", lw=1.6, label="_single cell")
            ax.add_patch(cell)
            outlined = True
    if regions.regions:
        label = "region no. (most interior cell)"
        handles.append(Line2D([], [], ls="none", marker="o", mfc="white", mec="k", label=label))
    if beside:
        handles.append(Line2D([], [], color="k", lw=0.8, label="no. of a thin region (leader)"))
    if outlined:
        handles.append(Patch(facecolor="none", edgecolor="k", lw=1.6, label="single-cell region"))
    for a, b, label in marks:
        # hollow, so that a region number on the same cell stays readable inside it
        (star,) = ax.plot([a], [b], ls="none", marker="*", ms=22, mfc="none", mec="tab:red",
                          mew=2.0, zorder=5, label=str(label))  # fmt: skip
        handles.append(star)
    ax.set_xlabel(f"{labels[0]} [arc-length fraction]")
    ax.set_ylabel(f"{labels[1]} [arc-length fraction]")
    if title:
        ax.set_title(title, fontsize="medium")
    ax.legend(
        handles=handles,
        loc="upper left",
        bbox_to_anchor=(1.02, 1.0),
        borderaxespad=0,
        fontsize="small",
    )
    return fig


# ---------------------------------------------------------------------------
# (c) coverage
# ---------------------------------------------------------------------------


def plot_coverage(
    cell_values,
    axis_names,
    axis_values,
    ax=None,
    *,
    value_label: str = "feasible combinations",
    annotate: bool | None = None,
) -> Figure:
    """Coverage of a 1-D (bars) or 2-D (heat map) grid of dimension cells; best cell marked.

    Parameters
    ----------
    cell_values : array_like (n1,) or (n1, n2)
        Coverage per cell (e.g. the number of feasible combinations).
    axis_names : str or sequence of str
        Axis labels with units, e.g. ``"link1_length [m]"``.
    axis_values : array_like or sequence of array_like
        Cell centres along each axis.
    ax : matplotlib.axes.Axes, optional
    value_label : str
        What the values count (colour bar / y label).
    annotate : bool, optional
        Write the values into the cells (default: for up to 150 cells).

    Returns
    -------
    matplotlib.figure.Figure
    """
    v = np.asarray(cell_values, dtype=float)
    names = (axis_names,) if isinstance(axis_names, str) else tuple(axis_names)
    if v.ndim == 1 and len(names) == 1 and np.ndim(axis_values[0]) == 0:
        axis_values = (axis_values,)
    values = tuple(np.asarray(a, dtype=float) for a in axis_values)
    if v.ndim not in (1, 2) or len(names) != v.ndim or len(values) != v.ndim:
        raise ArgumentError(
            f"plot_coverage: need a 1-D or 2-D cell_values with one name and one value array per "
            f"axis, got shape {v.shape}, {len(names)} names, {len(values)} axes"
        )
    if tuple(a.size for a in values) != v.shape:
        raise ArgumentError(f"plot_coverage: axis sizes {[a.size for a in values]} != {v.shape}")
    fig, ax = _figure(ax)
    best = np.unravel_index(int(np.nanargmax(v)), v.shape)
    annotate = v.size <= 150 if annotate is None else annotate
    if v.ndim == 1:
        x = values[0]
        width = 0.85 * (float(np.min(np.diff(x))) if x.size > 1 else 1.0)
        bars = ax.bar(x, v, width=width, color="0.7", edgecolor="k", lw=0.8)
        bars[best[0]].set_hatch("//")
        bars[best[0]].set_facecolor("0.45")
        ax.set_xlabel(names[0])
        ax.set_ylabel(value_label)
        if annotate:
            ax.bar_label(bars, fmt="%g", fontsize="small", padding=2)
        ax.margins(y=0.12)
        ax.legend(
            handles=[Patch(facecolor="0.45", edgecolor="k", hatch="//", label="best cell")],
            loc="best",
            fontsize="small",
        )
        return fig
    x, y = values
    mesh = ax.pcolormesh(x, y, v.T, cmap="viridis", shading="nearest")
    fig.colorbar(mesh, ax=ax, label=value_label)
    if annotate:
        mid = 0.5 * (np.nanmin(v) + np.nanmax(v))
        for i in range(x.size):
            for j in range(y.size):
                ax.text(
                    x[i],
                    y[j],
                    f"{v[i, j]:g}",
                    ha="center",
                    va="center",
                    fontsize="x-small",
                    color="k" if v[i, j] > mid else "white",
                )
    dx = float(np.min(np.diff(x))) if x.size > 1 else 1.0
    dy = float(np.min(np.diff(y))) if y.size > 1 else 1.0
    ax.add_patch(
        Rectangle(
            (x[best[0]] - dx / 2, y[best[1]] - dy / 2),
            dx,
            dy,
            fill=False,
            edgecolor="k",
            lw=2.5,
            label="best cell",
        )
    )
    ax.set_xlabel(names[0])
    ax.set_ylabel(names[1])
    ax.legend(loc="lower center", bbox_to_anchor=(0.5, 1.02), fontsize="small", borderaxespad=0)
    return fig
