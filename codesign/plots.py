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
- :func:`plot_coverage`: coverage of a 1-D or 2-D grid of dimension cells.

Import convention::

    import codesign as cds
    from codesign.plots import plot_gain_section

    fig = plot_gain_section(gmap)
    fig.savefig("section.png", dpi=150)
"""

from __future__ import annotations

import math
import textwrap

import numpy as np
from matplotlib import patheffects
from matplotlib.collections import LineCollection
from matplotlib.colors import Normalize, TwoSlopeNorm
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch, Polygon, Rectangle, Wedge
from matplotlib.path import Path
from matplotlib.transforms import Bbox

from codesign.errors import ArgumentError
from codesign.maps import GainMap, GainSweep, stable_regions

__all__ = [
    "plot_coverage",
    "plot_gain_section",
    "plot_grasp",
    "plot_regions",
    "plot_sweep",
]

_CERTIFIED_GREY = "0.72"
_HATCH_COLOUR = "0.25"


def _figure(ax, figsize=(6.4, 4.8)):
    """``(fig, ax)``: a new constrained-layout figure when ``ax`` is None."""
    if ax is None:
        fig = Figure(figsize=figsize, layout="constrained")
        return fig, fig.add_subplot()
    return ax.figure, ax


def _unit(unit: str) -> str:
    """``"N*m/rad"`` → ``"N·m/rad"`` for labels."""
    return unit.replace("*", "·")


def _label(name: str, unit: str) -> str:
    return f"{name} [{_unit(unit)}]"


def _clipped_margin(margin: np.ndarray) -> np.ndarray:
    """Margin in [−1, 1] (``-inf`` where α ≤ 0 or β ≤ 0 becomes −1)."""
    return np.clip(np.nan_to_num(np.asarray(margin, dtype=float), neginf=-1.0), -1.0, 1.0)


def _crosses(z: np.ndarray, level: float) -> bool:
    return bool(np.nanmin(z) < level < np.nanmax(z))


def _hatched_region(ax, x, y, z, level, top, hatch):
    """Hatched, unfilled region ``z > level`` (contourf with a transparent face)."""
    cs = ax.contourf(x, y, z, levels=[level, top], colors="none", hatches=[hatch])
    cs.set_edgecolor(_HATCH_COLOUR)
    cs.set_linewidth(0.0)
    return cs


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
# (b) grasp
# ---------------------------------------------------------------------------


def _nice(value: float) -> float:
    """The largest 1, 2 or 5 × 10^k not above ``value``."""
    if not value > 0:
        return 1.0
    k = 10.0 ** math.floor(math.log10(value))
    return max(m * k for m in (1.0, 2.0, 5.0) if m * k <= value * (1 + 1e-12))


def plot_grasp(model, point, shape=None, ax=None, *, force_scale: float | None = None) -> Figure:
    """The grasp to scale: object, links, joints, pads, forces, friction cones, approaches.

    Parameters
    ----------
    model : codesign.model.GraspModel
    point : codesign.model.GraspPoint
    shape : codesign.objects.Shape, optional
        The object's shape, drawn at the pose ``point.q[:3]`` with its centroid
        at the body-frame origin. Without it the object is shown by its
        osculating arcs (or flat segments) at the contacts.
    ax : matplotlib.axes.Axes, optional
    force_scale : float, optional
        Arrow length per newton [m/N]; default: the largest force is 0.15
        of the scene's extent. A reference arrow gives the scale.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = _figure(ax, figsize=(7.2, 5.4))
    q = np.asarray(point.q, dtype=float)
    pose = model.kinematics.pose(q_g=q[3:], dims=point.dims)
    cs = model.contacts(point, q)
    centres, radii = np.asarray(pose.pad_centres).T, np.asarray(pose.pad_radii)
    handles = []
    # ---- object ----
    if shape is not None:
        boundary = shape.point_at(np.linspace(0.0, 1.0, 720, endpoint=False))
        centroid = shape.mass_properties(1.0, 1.0).centroid
        outline = boundary.in_world(q[:3], origin=centroid).points
        ax.add_patch(Polygon(outline, closed=True, facecolor="0.93", edgecolor="k", lw=1.2))
        handles.append(Patch(facecolor="0.93", edgecolor="k", label="object"))
    else:
        half = 2.0 * float(np.max(radii))
        for i in range(model.k):
            x, n, t = cs.object_points[i], cs.normals[i], cs.tangents[i]
            kappa = float(point.geometry.curvature[i])
            if kappa > 0:
                rho = 1.0 / kappa
                c = x + rho * n  # centre of curvature: into the object
                phi = np.linspace(-half / rho, half / rho, 60)
                base = math.atan2(-n[1], -n[0])
                arc = c + rho * np.column_stack([np.cos(base + phi), np.sin(base + phi)])
            else:
                arc = x + np.outer(np.linspace(-half, half, 2), t)
            ax.plot(arc[:, 0], arc[:, 1], color="k", lw=1.2)
        handles.append(Line2D([], [], color="k", lw=1.2, label="object (at the contacts)"))
    # ---- gripper ----
    starts, ends = np.asarray(pose.link_start).T, np.asarray(pose.link_end).T
    for a, b in zip(starts, ends, strict=True):
        ax.plot([a[0], b[0]], [a[1], b[1]], color="0.35", lw=6, solid_capstyle="round", zorder=2)
    if len(starts):
        handles.append(Line2D([], [], color="0.35", lw=6, label="links"))
    joint_r = 0.3 * float(np.min(radii))
    for o in np.asarray(pose.joint_origins).T:
        ax.add_patch(Circle(o, joint_r, facecolor="white", edgecolor="k", lw=1.2, zorder=3))
    if model.n_g:
        handles.append(Line2D([], [], ls="none", marker="o", mfc="white", mec="k", label="joints"))
    for c, r in zip(centres, radii, strict=True):
        ax.add_patch(Circle(c, r, facecolor="0.8", edgecolor="k", lw=1.0, zorder=3, label="_pad"))
    handles.append(Patch(facecolor="0.8", edgecolor="k", label="pads"))
    # ---- forces, cones, approach ----
    forces = np.asarray(cs.forces)
    f_max = float(np.max(np.linalg.norm(forces, axis=1), initial=0.0))
    pts = np.vstack([centres, starts, ends, cs.object_points])
    scene = float(np.max(np.ptp(pts, axis=0))) if len(pts) > 1 else float(np.max(radii)) * 4
    if force_scale is None:
        force_scale = 0.15 * scene / f_max if f_max > 0 else 1.0
    if not (isinstance(force_scale, int | float) and force_scale > 0):
        raise ArgumentError(f"plot_grasp: force_scale must be > 0 [m/N], got {force_scale!r}")
    mu = float(getattr(model.contact_law, "mu", 0.0))
    cone_len = 1.5 * float(np.max(radii))
    for i in range(model.k):
        x, n = cs.object_points[i], cs.normals[i]
        axis = math.degrees(math.atan2(n[1], n[0]))
        half = math.degrees(math.atan(mu))
        ax.add_patch(
            Wedge(
                x,
                cone_len,
                axis - half,
                axis + half,
                facecolor=(0.5, 0.5, 0.5, 0.22),
                edgecolor="0.45",
                lw=0.8,
                zorder=4,
            )
        )
    handles.append(
        Patch(
            facecolor=(0.5, 0.5, 0.5, 0.22), edgecolor="0.45", label=f"friction cones (μ = {mu:g})"
        )
    )
    quiver = ax.quiver(
        cs.object_points[:, 0],
        cs.object_points[:, 1],
        forces[:, 0],
        forces[:, 1],
        angles="xy",
        scale_units="xy",
        scale=1.0 / force_scale,
        color="k",
        width=0.005,
        zorder=6,
    )
    ref = _nice(f_max) if f_max > 0 else 1.0
    ax.quiverkey(quiver, 0.12, 0.06, ref, f"{ref:g} N", labelpos="E", coordinates="axes")
    handles.append(Line2D([], [], color="k", marker=">", ms=6, lw=1.5, label="contact forces"))
    approach_len = 2.5 * float(np.max(radii))
    for i in range(model.k):
        d = cs.normals[i] + float(point.slopes[i]) * cs.tangents[i]
        d = d / np.linalg.norm(d)
        c = centres[i]
        ax.annotate(
            "",
            xy=c,
            xytext=c - approach_len * d,
            zorder=5,
            arrowprops={"arrowstyle": "->", "linestyle": "--", "color": "k", "lw": 1.0},
        )
    handles.append(Line2D([], [], color="k", ls="--", lw=1.0, label="approach directions"))
    # ---- frame ----
    extra = np.vstack([pts, centres - approach_len, centres + approach_len])
    lo, hi = extra.min(axis=0), extra.max(axis=0)
    pad = 0.08 * float(np.max(hi - lo))
    ax.update_datalim(np.vstack([lo - pad, hi + pad]))
    ax.autoscale_view()
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(
        handles=handles,
        loc="upper left",
        bbox_to_anchor=(1.02, 1.0),
        borderaxespad=0,
        fontsize="small",
    )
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
    labels: tuple[str, str] = ("s₁: contact 1", "s₂: contact 2"),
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
