"""Shared helpers of the figures (private): new figures, units, hatched regions.

Import convention::

    from codesign.plots._common import _figure, unit_text
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

__all__ = ["unit_text"]

_CERTIFIED_GREY = "0.72"
_HATCH_COLOUR = "0.25"


def _figure(ax, figsize=(6.4, 4.8)):
    """``(fig, ax)``: a new constrained-layout figure when ``ax`` is None."""
    if ax is None:
        fig = Figure(figsize=figsize, layout="constrained")
        return fig, fig.add_subplot()
    return ax.figure, ax


def unit_text(unit: str) -> str:
    """A unit for reading: ``N*m/rad`` → ``N·m/rad``, ``kg*m^2`` → ``kg·m²``.

    The one unit formatting of the figures, their titles and the report's tables.
    """
    return str(unit).replace("*", "·").replace("^2", "²").replace("^3", "³")


def _unit(unit: str) -> str:
    """:func:`unit_text` for labels."""
    return unit_text(unit)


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
