"""The grasp to scale (private; re-exported by :mod:`codesign.plots`).

Import convention::

    from codesign.plots import ...
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch, Polygon, Wedge

from codesign.errors import ArgumentError
from codesign.plots._common import (
    _figure,
)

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
