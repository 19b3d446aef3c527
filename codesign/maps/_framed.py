"""A framed gain section in one call: :func:`framed_section` (private; re-exported by
:mod:`codesign.maps`).

Import convention::

    import codesign as cds
    from codesign.maps import framed_section
"""

from __future__ import annotations

from codesign.maps._framing import framed_ranges
from codesign.maps._sections import gain_section

__all__ = ["framed_section"]


def framed_section(model, point, axes, *, frame: str = "certified", resolution: int = 61,
                   span=2.0, search=None, bounds=None):  # fmt: skip
    """A gain section through a grasp, its axes framed on its region (:func:`framed_ranges`).

    Parameters
    ----------
    model : codesign.model.GraspModel
    point : codesign.model.GraspPoint
    axes : (str, str)
    frame : {"certified", "stable", "auto"}
        The region the axes frame; ``"auto"``: the plain spans.
    resolution : int
        Grid points per axis.
    span : float or (float, float)
        Fallback half-range relative to the grasp's gains [-].
    search : ((float, float), (float, float)), optional
        Per axis, where the framing searches the region's edges [gain units]
        (e.g. a study's gain bounds); unused by ``frame="auto"``.
    bounds : ((float, float) or None, (float, float) or None), optional
        Per axis, the gain bounds [gain units]: a framed range that reaches one
        ends a modest margin past it (:func:`framed_ranges`) and the map records
        them for its figure (:attr:`GainMap.bounds`); ``"auto"`` ranges are only
        recorded against them. Default: ``search`` (a search range given is
        the design space's gain bounds); ``(None, None)`` for none.

    Returns
    -------
    codesign.maps.GainMap
    """
    if bounds is None and search is not None:
        bounds = list(search)
    if frame == "auto":
        return gain_section(model, point, axes, resolution=resolution, span=span, frame="auto",
                            bounds=bounds)  # fmt: skip
    ranges = framed_ranges(model, point, axes, which=frame, span=span,
                           search=None if search is None else list(search),
                           bounds=bounds)  # fmt: skip
    return gain_section(model, point, axes, ranges=ranges, resolution=resolution, span=span,
                        frame=frame)  # fmt: skip
