"""Stability maps and gain sweeps (private; re-exported by :mod:`codesign.plots`).

Import convention::

    from codesign.plots import ...
"""

from __future__ import annotations

import math
import textwrap

import numpy as np
from matplotlib import patheffects
from matplotlib.colors import Normalize, TwoSlopeNorm
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Rectangle
from matplotlib.path import Path
from matplotlib.transforms import Bbox

from codesign.errors import ArgumentError
from codesign.maps import GainMap, GainSweep
from codesign.plots._common import (
    _CERTIFIED_GREY,
    _HATCH_COLOUR,
    _clipped_margin,
    _crosses,
    _figure,
    _hatched_region,
    _label,
    _unit,
)

# ---------------------------------------------------------------------------
# (a) gain section
# ---------------------------------------------------------------------------


_BAR_LABEL = "design's distance to certified edge"


def _robustness_bars(ax, gain_map: GainMap) -> list:
    """Bars from the design to each certified edge found within the frame (the lines drawn).

    An edge that was not found (distance ``inf``) or lies outside the axes'
    range gets no bar: a bar always ends at an edge, marked by a tick.
    """
    x0, y0 = gain_map.design
    limits = [(float(np.min(v)), float(np.max(v))) for v in gain_map.values]
    drawn = []
    for r, horizontal, (lo, hi) in zip(gain_map.robustness, (True, False), limits, strict=False):
        e = r.certified
        if not e.inside:
            continue
        for dist, sign in ((e.down, -1.0), (e.up, 1.0)):
            edge = r.value + sign * dist
            if not (math.isfinite(edge) and dist > 0 and lo <= edge <= hi):
                continue
            xs, ys = ([r.value, edge], [y0, y0]) if horizontal else ([x0, x0], [r.value, edge])
            drawn += ax.plot(xs, ys, color="k", lw=1.0, marker="|" if horizontal else "_", ms=9,
                             markevery=[1], label=_BAR_LABEL)  # fmt: skip
    return drawn


def _data_paths(artist) -> list[Path]:
    """The paths an artist draws, in data coordinates (lines, collections, patches)."""
    if isinstance(artist, Line2D):
        xy = np.asarray(artist.get_xydata(), dtype=float).reshape(-1, 2)
        return [Path(xy[np.all(np.isfinite(xy), axis=1)])]
    if isinstance(artist, Patch):
        return [artist.get_patch_transform().transform_path(artist.get_path())]
    return list(getattr(artist, "get_paths", list)())


def _shows(ax, artist, filled: bool = False) -> bool:
    """Whether ``artist`` draws anything inside the axes' view limits.

    A vertex inside the view, or (for outlines) a segment crossing it; with
    ``filled`` also a filled area that covers the whole view.
    """
    (x0, x1), (y0, y1) = sorted(ax.get_xlim()), sorted(ax.get_ylim())
    view = Bbox.from_extents(x0, y0, x1, y1)
    for path in _data_paths(artist):
        v = np.asarray(path.vertices, dtype=float)
        v = v[np.all(np.isfinite(v), axis=1)]
        if not v.size:
            continue
        inside = (x0 <= v[:, 0]) & (v[:, 0] <= x1) & (y0 <= v[:, 1]) & (v[:, 1] <= y1)
        if np.any(inside) or (len(v) > 1 and path.intersects_bbox(view, filled=filled)):
            return True
    return False


def _legend_of_drawn(ax, entries, **kwargs):
    """A legend of only those ``(proxy, artists, filled)`` entries whose artists show in the axes.

    Each entry's artists carry its label too, so the legend's texts can be
    matched to what is drawn.
    """
    handles = []
    for proxy, artists, filled in entries:
        if any(_shows(ax, a, filled) for a in artists):
            handles.append(proxy)
    return ax.legend(handles=handles, **kwargs)


_BOUNDS_DASH = (0, (6, 3))
"""Dash pattern of the gain-bounds rectangle."""


def _num(x: float) -> str:
    """``x`` to 4 significant digits with a typographic minus."""
    return f"{x:.4g}".replace("-", "−")


def _bounds_box(ax, gain_map: GainMap):
    """The gain bounds as a dashed rectangle (open ends beyond the view), or None."""
    if len(gain_map.bounds) != 2 or any(b is None for b in gain_map.bounds):
        return None
    ends = []
    for (lo, hi), v in zip(gain_map.bounds, gain_map.values, strict=True):
        w = float(np.max(v) - np.min(v))
        ends.append((lo if math.isfinite(lo) else float(np.min(v)) - w,
                     hi if math.isfinite(hi) else float(np.max(v)) + w))  # fmt: skip
    (xa, xb), (ya, yb) = ends
    box = Rectangle((xa, ya), xb - xa, yb - ya, facecolor="none", edgecolor="k", lw=1.6,
                    ls=_BOUNDS_DASH, zorder=4, label="gain bounds")  # fmt: skip
    ax.add_patch(box)
    return box


def _frame_notes(gain_map: GainMap) -> list[str]:
    """In words: the crops of the frame and where it runs past the gain bounds."""
    notes = []
    f = gain_map.framing
    if f is not None:
        for i, (a, c) in enumerate(zip(f.axes, f.crop, strict=True)):
            if not c < 1.0:
                continue
            lo, hi = float(np.min(gain_map.values[i])), float(np.max(gain_map.values[i]))
            text = (f"{a} cropped to [{_num(lo)}, {_num(hi)}] {_unit(gain_map.units[i])} so "
                    f"that the {f.region} region fills {f.fill:.0%} of the frame")  # fmt: skip
            if i < len(f.robustness):
                r = f.robustness[i]
                e = getattr(r, f.region)
                found = [r.value + sign * d for d, sign in ((e.down, -1), (e.up, 1))
                         if math.isfinite(d)]  # fmt: skip
                if not found:
                    text += (f" (through the design it has no edge along {a} within "
                             f"[{_num(r.extent[0])}, {_num(r.extent[1])}])")  # fmt: skip
                else:
                    where = " and ".join(_num(v) for v in found)
                    out = all(not lo <= v <= hi for v in found)
                    text += (f" (through the design its edges along {a} are at {where}"
                             f"{', outside the frame' if out else ''})")  # fmt: skip
            notes.append(text)
    past = []
    for a, b, v in zip(gain_map.axes, gain_map.bounds, gain_map.values, strict=False):
        if b is not None and (np.min(v) < b[0] or np.max(v) > b[1]):
            past.append(a)
    if past:
        notes.append(f"the frame extends beyond the gain bounds (dashed) on {', '.join(past)}")
    return notes


_COLOURS = ("region", "margin", "decay")
"""What :func:`plot_gain_section` colours: the binary regions, the criterion margin, σ."""


def _colour_mesh(ax, fig, x, y, margin, sigma, colour):
    """The margin or decay-rate image under the region outlines, with its colour bar."""
    if colour == "margin":
        mesh = ax.pcolormesh(x, y, margin, cmap="viridis", vmin=-1.0, vmax=1.0,
                             shading="nearest")  # fmt: skip
        label = "criterion margin m [-], clipped to [−1, 1]"
    else:
        finite = sigma[np.isfinite(sigma)]
        lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (-1.0, 1.0)
        if lo < 0.0 < hi:
            norm = TwoSlopeNorm(vcenter=0.0, vmin=lo, vmax=hi)
        else:
            norm = Normalize(vmin=lo, vmax=hi if hi > lo else lo + 1.0)
        mesh = ax.pcolormesh(x, y, sigma, cmap="viridis", norm=norm, shading="nearest")
        label = "exact decay rate σ [1/s]"
    bar = fig.colorbar(mesh, ax=ax, location="bottom", shrink=0.8, aspect=30, pad=0.02)
    bar.set_label(label)
    if colour == "margin":
        bar.set_ticks([-1.0, -0.5, 0.0, 0.5, 1.0])
    return mesh


def plot_gain_section(
    gain_map: GainMap,
    ax=None,
    *,
    colour: str = "region",
    margin_colorbar: bool = False,
    show_robustness: bool = True,
    title: str | None = None,
) -> Figure:
    """Figure-2 style cross-section of the stability regions in a gain plane.

    The criterion's certified region (``m > 0``) is filled light grey, the
    exactly stable region (``σ > sigma_tol``) is hatched and outlined by the
    contour ``σ = sigma_tol``; the design point is a star, with its distances to
    the certified region's edges as bars along both axes. With ``colour`` the
    criterion margin or the exact decay rate is drawn as a ``viridis`` image
    with a labelled colour bar (below the axes) instead of the fills, the
    regions' outlines (``m = 0`` dotted, ``σ = sigma_tol`` solid) on top.

    The map's gain bounds (:attr:`codesign.maps.GainMap.bounds`, e.g. the
    study's) are a dashed rectangle labelled "gain bounds". Notes right of the
    axes state a crop of the frame (:attr:`codesign.maps.FramedRanges.crop`)
    with its reason and the axes on which the frame extends beyond the bounds.
    The legend lists only what is drawn inside the axes.

    Parameters
    ----------
    gain_map : codesign.maps.GainMap
        A 2-D section (``gain_section``); axis 0 is drawn along x.
    ax : matplotlib.axes.Axes, optional
        Where to draw; default a new figure.
    colour : {"region", "margin", "decay"}
        What the plane is coloured by: the binary regions (default), the
        criterion margin ``m`` [-] (clipped to [−1, 1]) or the exact decay rate
        ``σ`` [1/s] (its zero at the middle of the colour bar when the map
        has both signs).
    margin_colorbar : bool
        Same as ``colour="margin"`` (kept for older callers).
    show_robustness : bool
        Draw the design's distances to the certified edges.
    title : str, optional
        Default: the fixed gains.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    codesign.errors.ArgumentError
        Not a 2-D :class:`~codesign.maps.GainMap`, or an unknown ``colour``.
    """
    if not isinstance(gain_map, GainMap) or len(gain_map.axes) != 2:
        raise ArgumentError("plot_gain_section: gain_map must be a 2-D GainMap (gain_section)")
    if colour not in _COLOURS:
        raise ArgumentError(f"plot_gain_section: colour must be one of {', '.join(_COLOURS)}; "
                            f"got {colour!r}")  # fmt: skip
    if margin_colorbar and colour == "region":
        colour = "margin"
    coloured = colour != "region"
    fig, ax = _figure(ax, figsize=(7.6, 5.6) if coloured else (7.6, 4.8))
    x, y = gain_map.values
    margin = _clipped_margin(gain_map.margin).T
    sigma = np.asarray(gain_map.decay_rate, dtype=float).T
    tol = gain_map.sigma_tol
    entries = []  # (legend proxy, the artists it stands for, filled)
    halo = [patheffects.withStroke(linewidth=3.2, foreground="white")] if coloured else None
    if coloured:
        _colour_mesh(ax, fig, x, y, margin, sigma, colour)
    if np.any(gain_map.certified) and not coloured:
        label = "criterion certifies (m > 0)"
        cs = ax.contourf(x, y, margin, levels=[0.0, 1.5], colors=[_CERTIFIED_GREY])
        cs.set_label(label)
        entries.append((Patch(facecolor=_CERTIFIED_GREY, edgecolor="0.35", label=label), [cs],
                        True))  # fmt: skip
    if _crosses(margin, 0.0):
        style = {"colors": "k", "linewidths": 1.6, "linestyles": ":"} if coloured else {
            "colors": "0.35", "linewidths": 0.8}  # fmt: skip
        cs = ax.contour(x, y, margin, levels=[0.0], **style)
        if coloured:
            cs.set_path_effects(halo)
            label = "certified edge (m = 0)"
            cs.set_label(label)
            entries.append((Line2D([], [], color="k", lw=1.6, ls=":", label=label), [cs],
                            False))  # fmt: skip
    if np.any(sigma > tol) and not coloured:
        label = "exactly stable (σ > 0)"
        cs = _hatched_region(ax, x, y, sigma, tol, max(float(np.nanmax(sigma)), tol) + 1.0, "//")
        cs.set_label(label)
        entries.append((Patch(facecolor="none", edgecolor=_HATCH_COLOUR, hatch="//", label=label),
                        [cs], True))  # fmt: skip
    if _crosses(sigma, tol):
        label = "exact edge (σ = 0)"
        cs = ax.contour(x, y, sigma, levels=[tol], colors="k", linewidths=1.6)
        cs.set_label(label)
        if coloured:
            cs.set_path_effects(halo)
        entries.append((Line2D([], [], color="k", lw=1.6, label=label), [cs], False))
    box = _bounds_box(ax, gain_map)
    if box is not None:
        if coloured:
            box.set_path_effects(halo)
        entries.append((Line2D([], [], color="k", lw=1.6, ls=_BOUNDS_DASH, label=box.get_label()),
                        [box], False))  # fmt: skip
    x0, y0 = gain_map.design
    bars = _robustness_bars(ax, gain_map) if show_robustness else []
    if bars:
        entries.append((Line2D([], [], color="k", lw=1.0, marker="|", ms=9, label=_BAR_LABEL),
                        bars, False))  # fmt: skip
    style = {"ls": "none", "marker": "*", "ms": 13, "mfc": "white", "mec": "k", "mew": 1.2}
    (star,) = ax.plot([x0], [y0], label="design", zorder=5, **style)
    entries.append((Line2D([], [], label="design", **style), [star], False))
    ax.set_xlim(x[0], x[-1])
    ax.set_ylim(y[0], y[-1])
    ax.set_xlabel(_label(gain_map.axes[0], gain_map.units[0]))
    ax.set_ylabel(_label(gain_map.axes[1], gain_map.units[1]))
    if title is None:
        title = ", ".join(f"{n} = {v:.4g} {_unit(u)}" for n, v, u in gain_map.fixed_gains)
    if title:
        ax.set_title(title, fontsize="medium")
    _legend_of_drawn(ax, entries, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0,
                     fontsize="small", framealpha=0.9)  # fmt: skip
    notes = _frame_notes(gain_map)
    if notes:
        text = "\n".join(textwrap.fill(f"• {n}", 40, subsequent_indent="  ") for n in notes)
        ax.text(1.02, 0.0, text, transform=ax.transAxes, ha="left", va="bottom",
                fontsize="small", gid="frame notes")  # fmt: skip
    return fig


# ---------------------------------------------------------------------------
# (e) sweep
# ---------------------------------------------------------------------------


def plot_sweep(sweep: GainSweep, ax=None) -> Figure:
    """Criterion margin (left axis) and exact decay rate (right axis) along one gain.

    The zero lines of both axes coincide; the margin's sign changes are dotted
    verticals, the decay rate's dash-dotted, the design value a grey band line.

    Parameters
    ----------
    sweep : codesign.maps.GainSweep
    ax : matplotlib.axes.Axes, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    if not isinstance(sweep, GainSweep):
        raise ArgumentError(f"plot_sweep: sweep must be a GainSweep, got {type(sweep).__name__}")
    fig, ax = _figure(ax)
    v = sweep.values
    (h1,) = ax.plot(v, _clipped_margin(sweep.margin), color="k", lw=1.6, label="criterion margin m")
    ax.set_ylim(-1.1, 1.1)
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel(_label(sweep.gain, sweep.unit))
    ax.set_ylabel("criterion margin m [-], clipped at −1")
    ax2 = ax.twinx()
    sigma = np.asarray(sweep.decay_rate, dtype=float)
    (h2,) = ax2.plot(v, sigma, color="tab:blue", ls="--", lw=1.6, label="decay rate σ")
    s = 1.1 * float(np.max(np.abs(sigma), initial=0.0)) or 1.0
    ax2.set_ylim(-s, s)
    ax2.set_ylabel("exact decay rate σ [1/s]")
    handles = [h1, h2]
    for x in sweep.sign_changes("margin"):
        ax.axvline(x, color="k", ls=":", lw=1.2)
    if len(sweep.sign_changes("margin")):
        handles.append(Line2D([], [], color="k", ls=":", lw=1.2, label="m changes sign"))
    for x in sweep.sign_changes("decay_rate"):
        ax.axvline(x, color="tab:blue", ls="-.", lw=1.2)
    if len(sweep.sign_changes("decay_rate")):
        handles.append(Line2D([], [], color="tab:blue", ls="-.", lw=1.2, label="σ changes sign"))
    if v.min() <= sweep.design_value <= v.max():
        handles.append(ax.axvline(sweep.design_value, color="0.5", lw=3, alpha=0.5, label="design"))
    ax.set_xlim(v.min(), v.max())
    ax.legend(
        handles=handles,
        loc="lower center",
        bbox_to_anchor=(0.5, 1.02),
        ncol=3,
        fontsize="small",
        borderaxespad=0,
    )
    return fig
