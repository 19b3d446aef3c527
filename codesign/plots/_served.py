"""The objects one refined gripper serves (private; re-exported by :mod:`codesign.plots`).

Import convention::

    from codesign.plots import plot_served
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from codesign.errors import ArgumentError

# ---------------------------------------------------------------------------
# objects × margin and decay rate for one gripper
# ---------------------------------------------------------------------------

_SERVED = "0.45"
_CONFIRMED_HATCH = "//"


def plot_served(names, margin, decay_rate, served, simulation=None, axes=None, *,
                title: str = "") -> Figure:  # fmt: skip
    """Each object's criterion margin and decay rate with the one refined gripper.

    Two panels sharing the object axis: the margin ``m`` [-] and the decay rate
    ``σ = −max Re λ(A)`` [1/s] of each object's refined grasp, one bar per object
    in the given order. Served objects (verified and certified) are dark bars,
    hatched where the nonlinear simulation confirms the decay; an object the
    gripper does not serve has no bar and is labelled "not served".

    Parameters
    ----------
    names : sequence of str
        Object names (n).
    margin, decay_rate : array_like (n,)
        Margin [-] and decay rate [1/s] per object (NaN where not served).
    served : array_like of bool (n,)
        The refined gripper serves the object (verified and certified).
    simulation : sequence of str, optional
        The simulation's verdict per object (``"decays"`` confirms).
    axes : pair of matplotlib.axes.Axes, optional
        Where to draw the margin and the decay rate (default: a new figure).
    title : str
        The figure's title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    names = [str(n) for n in names]
    n = len(names)
    m = np.asarray(margin, dtype=float).reshape(-1)
    s = np.asarray(decay_rate, dtype=float).reshape(-1)
    ok = np.asarray(served, dtype=bool).reshape(-1)
    sim = [""] * n if simulation is None else [str(v) for v in simulation]
    if n == 0 or not (m.size == s.size == ok.size == len(sim) == n):
        raise ArgumentError(
            f"plot_served: need one margin, decay rate, served flag (and simulation verdict) "
            f"per object; got {n} names, {m.size}, {s.size}, {ok.size}, {len(sim)}"
        )
    if axes is None:
        fig = Figure(figsize=(8.0, max(2.4, 1.2 + 0.28 * n)), layout="constrained")
        axes = fig.subplots(1, 2, sharey=True)
    ax_m, ax_s = axes
    fig = ax_m.figure
    y = np.arange(n)
    confirmed = np.array([v == "decays" for v in sim]) & ok
    for ax, values, label in ((ax_m, m, "criterion margin m [-]"),
                              (ax_s, s, "decay rate σ [1/s]")):  # fmt: skip
        shown = np.where(ok & np.isfinite(values), values, 0.0)
        bars = ax.barh(y, shown, height=0.7, color=np.where(ok, _SERVED, "1.0"),
                       edgecolor="k", lw=0.6)  # fmt: skip
        for bar, c in zip(bars, confirmed, strict=True):
            if c:
                bar.set_hatch(_CONFIRMED_HATCH)
        ax.set_xlabel(label)
        ax.axvline(0.0, color="k", lw=0.8)
        ax.grid(axis="x", color="0.85", lw=0.6)
        ax.set_axisbelow(True)
    for i in np.flatnonzero(~ok):
        ax_m.text(0.02, i, "not served", transform=ax_m.get_yaxis_transform(),
                  va="center", fontsize="small", style="italic")  # fmt: skip
    finite = m[ok & np.isfinite(m)]
    ax_m.set_xlim(min(0.0, float(finite.min()) if finite.size else 0.0), 1.0)
    ax_m.set_yticks(y, names, fontsize="small" if n > 12 else "medium")
    ax_m.invert_yaxis()
    handles = [Patch(facecolor=_SERVED, edgecolor="k", label="served (certified)")]
    if confirmed.any():
        handles.append(Patch(facecolor=_SERVED, edgecolor="k", hatch=_CONFIRMED_HATCH,
                             label="simulation: decays"))  # fmt: skip
    fig.legend(handles=handles, loc="outside lower center", ncols=len(handles),
               fontsize="small", frameon=False)  # fmt: skip
    if title:
        fig.suptitle(title, fontsize="medium")
    return fig
