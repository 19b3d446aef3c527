"""Maps through a stored design, computed and appended to its results file.

``codesign map`` works on a finished file: the design is rebuilt and checked
(:func:`codesign.app.stored.design_point`), the map computed by the library
(:func:`codesign.maps.gain_section` or :func:`codesign.planning.grasp_region_map`)
and only then appended by :mod:`codesign.results` (``append_map``,
``append_region_map``). The file's ``status`` is left as it is.

Import convention::

    import codesign as cds
    cds.app.maps.compute_map("results/whole_arm_ellipse.h5", "design0", axes=("kps", "kpas"))
    cds.app.maps.compute_region_map("results/whole_arm_ellipse.h5", "design0")
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from codesign import results as cres
from codesign._runtime.signals import stopping
from codesign.app.compose import gain_bounds, solve_policy, synthesis_spec
from codesign.app.stored import design_point, load_study
from codesign.errors import ModelError, ResultsError
from codesign.maps import framed_section, gain_section
from codesign.planning import grasp_region_map
from codesign.synthesis import solvers_for

__all__ = [
    "COLOURS",
    "MAP_SUFFIX",
    "compute_map",
    "compute_region_map",
    "design_grasp",
    "search_bounds",
    "section_through",
]

MAP_SUFFIX = {"certified": "", "stable": "_stable", "auto": "_auto"}
"""Suffix of a map's name ``<design>_<a>_<b><suffix>`` by its framing."""

COLOURS = ("region", "margin", "decay")
"""What a map's figure colours (its ``colour`` attribute): regions, criterion margin, σ."""


def section_through(model, point, study, axes, *, frame: str = "certified",
                    resolution: int = 61, span=2.0):  # fmt: skip
    """A gain section through a design, framed on its region within the study's gain bounds.

    The framing's 1-D edge searches (:func:`codesign.maps.framed_ranges`) stay
    inside the study's ``[control]`` gain bounds, so a ``"stable"`` map shows the
    exactly stable region the design space can reach, not edges beyond it; a
    framed range that reaches a bound ends 10 % of the bounds' width past it,
    and the map records the bounds (:attr:`codesign.maps.GainMap.bounds`) for
    its figure to draw.

    Parameters
    ----------
    model : codesign.model.GraspModel
    point : codesign.model.GraspPoint
    study : codesign.study.Study
    axes : (str, str)
    frame : {"certified", "stable", "auto"}
    resolution : int
        Grid points per axis.
    span : float or (float, float)
        Fallback half-range relative to the design's gains [-].

    Returns
    -------
    codesign.maps.GainMap
    """
    return framed_section(model, point, axes, frame=frame, resolution=resolution, span=span,
                          search=search_bounds(model, study, axes))  # fmt: skip


def search_bounds(model, study, axes) -> tuple:
    """The study's ``[control]`` gain bounds of two axes: ``((lo, hi), (lo, hi))`` [gain units]."""
    lower, upper = gain_bounds(study)
    names = model.controller.gain_names
    return tuple((float(lower[names.index(a)]), float(upper[names.index(a)])) for a in axes)


def _check_name(what: str, name) -> str:
    text = str(name)
    if not isinstance(name, str | int) or isinstance(name, bool) or not text or "/" in text:
        raise ResultsError(
            f"compute_map: {what} must be a non-empty name without '/', got {name!r}"
        )
    if text in (".", ".."):
        raise ResultsError(f"compute_map: {what} must not be {text!r}")
    return text


def compute_map(
    path,
    design_id,
    axes: tuple[str, str] = ("kpas", "kdas"),
    resolution: int = 61,
    span: float | Sequence[float] = 2.0,
    name: str | None = None,
    *,
    frame: str = "certified",
    ranges: Sequence[tuple[float, float] | None] | None = None,
    overwrite: bool = False,
    study_dir=None,
    colour: str = "region",
    warn: Callable[[str], None] | None = None,
) -> str:
    """Compute a gain section through a stored design and store it under ``/maps/<name>``.

    The design is rebuilt by :func:`design_point` (and checked against the stored
    linearisation), the section computed by :func:`codesign.maps.gain_section`,
    and only then is the file opened for writing; the map is written in the
    layout of ``ResultsWriter.write_map``. The file's ``status`` is not changed.

    Parameters
    ----------
    path : str or Path
        The results file (complete or not; no other process may be writing it).
    design_id : str or int
        The design the section goes through.
    axes : (str, str)
        Two gain names of the design's controller, e.g. ``("kpas", "kdas")``.
    resolution : int
        Grid points per axis, >= 2.
    span : float or (float, float)
        Fallback half-range of the axes relative to the design's gains [-] (one
        or one per axis), see :func:`codesign.maps.auto_range`.
    name : str, optional
        Group name; default ``"<design_id>_<axis0>_<axis1>"`` plus the frame's
        :data:`MAP_SUFFIX`.
    frame : {"certified", "stable", "auto"}
        How the axes are framed (:func:`section_through`): on the certified
        region (default), the exactly stable one, or the plain spans.
    ranges : ((lo, hi) or None, (lo, hi) or None), optional
        Explicit axis ranges [gain units]; they replace the framing.
    overwrite : bool
        Replace an existing map of that name; otherwise it is an error.
    study_dir : path-like, optional
        See :func:`design_point`.
    colour : {"region", "margin", "decay"}
        What the map's figure (``codesign plot``) colours: the binary regions,
        the criterion margin [-] or the exact decay rate [1/s]; stored as the
        map's attribute ``colour``.
    warn : callable, optional
        Told which map was replaced (with ``overwrite``); default :func:`warnings.warn`.

    Returns
    -------
    str
        The map's name.

    Raises
    ------
    codesign.errors.ResultsError
        Unknown design, an existing map without ``overwrite`` (checked before any
        work; the stored map is kept), or a file that
        cannot be opened for writing (e.g. a run still holds it).
    codesign.errors.ModelError
        Unknown gain or a design without gains, bad resolution/range.
    codesign.errors.VerificationError
        A design that does not rebuild.
    """
    path = Path(path)
    if isinstance(axes, str) or len(tuple(axes)) != 2:
        raise ModelError(f"compute_map: axes must be two gain names, got {axes!r}")
    axes = tuple(str(a) for a in axes)
    design = _check_name("design_id", design_id)
    if frame not in MAP_SUFFIX:
        raise ModelError(f"compute_map: frame must be one of {list(MAP_SUFFIX)}, got {frame!r}")
    if colour not in COLOURS:
        raise ModelError(f"compute_map: colour must be one of {list(COLOURS)}, got {colour!r}")
    default = f"{design}_{axes[0]}_{axes[1]}{MAP_SUFFIX[frame]}"
    name = default if name is None else _check_name("name", name)
    with cres.open(path, warn=False) as res:
        old = _described(res.maps.get(name), "/maps/", name)
        if old is not None and not overwrite:
            raise ResultsError(
                f"{path} already has {old}; it is kept (replace it with overwrite=True, "
                "codesign map --replace)"
            )
        model, point, _ = design_point(res, design, study_dir=study_dir)
        study = load_study(res, study_dir)
    names = model.controller.gain_names
    if not names:
        raise ModelError(
            f"compute_map: design {design!r} of {path} has no controller gains (topology "
            f"{model.topology.name!r} has no joints); a gain map needs two of them"
        )
    unknown = [a for a in axes if a not in names]
    if unknown or axes[0] == axes[1]:
        raise ModelError(
            f"compute_map: axes must be two different gains of design {design!r}, one of "
            f"{', '.join(names)}; got {','.join(axes)}"
        )
    if ranges is not None:
        gmap = gain_section(model, point, axes, ranges=ranges, resolution=resolution, span=span,
                            bounds=search_bounds(model, study, axes))  # fmt: skip
    else:
        gmap = section_through(model, point, study, axes, frame=frame, resolution=resolution,
                               span=span)  # fmt: skip
    stored = _Coloured(gmap, colour)
    stored_name = _store(path, lambda: cres.append_map(path, name, stored, design=design,
                                                       overwrite=True))  # fmt: skip
    if old is not None:
        _say(warn, f"{path}: replaced {old} by a {' x '.join(map(str, gmap.margin.shape))} map")
    return stored_name


def _described(view, group: str, name: str) -> str | None:
    """``"/maps/<name> (61 x 61, kpas x kdas)"`` for a stored map view, or None."""
    if view is None:
        return None
    shape = " x ".join(str(n) for n in np.shape(getattr(view, "margin", getattr(view, "feasible",
                                                                                 ()))))  # fmt: skip
    return f"{group}{name} ({shape})"


def _say(warn: Callable[[str], None] | None, message: str) -> None:
    (warn or (lambda text: warnings.warn(text, stacklevel=3)))(message)


class _Coloured:
    """A gain map whose dataset also carries the figure's ``colour`` attribute."""

    def __init__(self, gmap, colour: str) -> None:
        self.gmap, self.colour = gmap, colour

    def to_dataset(self):
        return self.gmap.to_dataset().assign_attrs(colour=self.colour)


def design_grasp(res, design_id) -> tuple[float, float] | None:
    """Arc-length fractions ``(s1, s2)`` [-] of a stored two-pad design's own grasp.

    A run's design: the boundary samples of its combination; a planned design:
    its plan's best grasp. None when the file does not say (or k ≠ 2).
    """
    design = res.designs.get(str(design_id))
    if design is None:
        return None
    combos, obj = res.combinations.get(design.scenario), res.objects.get(design.scenario)
    if combos is not None and obj is not None and 0 <= design.combination < len(combos.indices):
        idx = np.asarray(combos.indices)[design.combination]
        return (float(obj.s[idx[0]]), float(obj.s[idx[1]])) if idx.size == 2 else None
    plan = res.plans.get(design.scenario)
    if plan is not None and np.asarray(plan.best_s).size == 2:
        return tuple(float(v) for v in np.asarray(plan.best_s))
    return None


def _own_cell(region, s) -> tuple[int, int]:
    """The grid cell of the region map nearest to the fractions ``s`` (periodic)."""
    grid = np.asarray(region.s, dtype=float)

    def nearest(v):
        d = np.abs(grid - v)
        return int(np.argmin(np.minimum(d, 1.0 - d)))

    return nearest(s[0]), nearest(s[1])


def compute_region_map(path, design_id, samples: int | None = None, name=None, *,
                       study_dir=None, overwrite: bool = False,
                       warn: Callable[[str], None] | None = None) -> str:  # fmt: skip
    """Grasp-region map (Bloss, 1993) of a stored design's gripper: ``/regions/<name>``.

    Every ordered pair of ``samples`` boundary samples of the design's object is tried
    with the design's dimensions held fixed (:func:`codesign.planning.grasp_region_map`);
    the file's status is left as it is. By default the study's own boundary samples
    (``[search] samples``) are used, so the map contains the samples the design's
    grasp was found at; a multiple of them refines it.

    Each pair is solved under the study's attempt policy (``[solver]``), as the
    run solved it. The design's own grasp must be in the map when the design is
    verified: if its cell is not feasible, ``warn`` (default
    :func:`warnings.warn`) says so, with the cell's status.

    Returns
    -------
    str
        The name the map was stored under (default ``<design>_regions``).
    """
    name = f"{design_id}_regions" if name is None else _check_name("name", name)
    with cres.open(path, warn=False) as res:
        old = _described(res.regions.get(name), "/regions/", name)
        if old is not None and not overwrite:
            raise ResultsError(
                f"{path} already has {old}; it is kept (replace it with overwrite=True, "
                "codesign map --replace)"
            )
        study = load_study(res, study_dir)
        if str(design_id) not in res.designs:
            raise ResultsError(f"{path}: no design {design_id!r}; stored: {list(res.designs)}")
        design = res.designs[str(design_id)]
        scenario_name = design.scenario
        own = design_grasp(res, design_id) if design.success else None
    spec = synthesis_spec(study)
    scenario = next((s for s in spec.scenarios if s.name == scenario_name), spec.scenarios[0])
    nlp = solvers_for(spec).nlp
    samples = study.search.samples if samples is None else samples
    region = grasp_region_map(nlp, scenario, np.asarray(design.dims, dtype=float), samples=samples,
                              policy=solve_policy(study))  # fmt: skip
    if own is not None:
        i, j = _own_cell(region, own)
        if not region.feasible[i, j]:
            why = f" ({region.message[i, j]})" if region.message[i, j] else ""
            message = (f"{design_id}'s own grasp (s1 = {own[0]:.4g}, s2 = {own[1]:.4g}) is not "
                       f"in its region map {name!r}: the pair there ended "
                       f"{region.status[i, j]}{why}")  # fmt: skip
            _say(warn, message)
    stored_name = _store(path, lambda: cres.append_region_map(path, name, region,
                                                              overwrite=overwrite))  # fmt: skip
    if old is not None:
        _say(warn, f"{path}: replaced {old} by a {' x '.join(map(str, region.feasible.shape))} map")
    return stored_name


def _store(path, append: Callable[[], str]) -> str:
    """Append a computed map unless a stop was requested meanwhile (the file is then unchanged).

    The map's computation is no safe point to stop at (IPOPT's solves end early
    on a request, so their outcome is not the map's); the append itself is atomic
    (:func:`codesign.results.append_map`).
    """
    with stopping("map", f"{path} is unchanged") as stop:
        stop.check()
        return append()
