"""Figures of a results file: the orchestration behind ``codesign plot``.

Everything stored is rendered with :mod:`codesign.plots`: every 2-D map
(Figure-2 style), every design (the grasp to scale and a sweep of the criterion
against the eigenvalues along ``kpas``, over :func:`sweep_values`), the coverage
of the dimension cells (:func:`cell_coverage`) and, for two-contact grippers,
the feasible grasps of the best cell and the stored grasp-region maps. The file
is only read (through :mod:`codesign.results`); stored designs are rebuilt and
checked by :func:`codesign.app.stored.design_point`.

Import convention::

    import codesign as cds
    paths = cds.app.figures.write_figures("results/whole_arm_ellipse.h5", "results/figures")
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from codesign import plots
from codesign import results as cres
from codesign.app.maps import design_grasp
from codesign.app.stored import _design_point, load_study
from codesign.errors import CodesignError, ModelError, ResultsError
from codesign.maps import (
    EdgeDistance,
    FramedRanges,
    GainMap,
    Robustness,
    affine_gains,
    auto_range,
    robustness,
    sweep,
)
from codesign.model import is_antisymmetric
from codesign.stability import StabilityRecord

__all__ = ["HEADLINE", "CellCoverage", "FigureItem", "cell_coverage", "draw_figures",
           "figure_items", "gain_map_from_view", "map_colour", "publish_headline", "sweep_values",
           "write_figures"]  # fmt: skip

HEADLINE = (
    "design_design0_grasp.png",
    "map_design0_kpas_kdas.png",
    "map_design0_kpas_kdas_stable.png",
    "design_design0_sweep_kpas.png",
)
"""The demo's figures the README shows (names as :func:`write_figures` writes them)."""


def gain_map_from_view(view: cres.MapView) -> GainMap:
    """A stored map as a :class:`codesign.maps.GainMap` (for :func:`codesign.plots`).

    The robustness distances come from the map's ``robustness_*`` attributes; the
    number of samples of their sweeps is not stored, so
    :attr:`codesign.maps.Robustness.resolution` is 0. Maps without those
    attributes get no robustness entries. The ranges' sources, the gain bounds
    (``gain_bounds_<axis>``) and the framing (``frame_*``, ``range_*``) are read
    back where stored, so the figure can draw the bounds and state a crop.

    Parameters
    ----------
    view : codesign.results.MapView

    Returns
    -------
    GainMap
    """
    a = view.attrs
    for key in ("gain_names", "gain_units", "gains"):
        if key not in a:
            raise ResultsError(f"gain_map_from_view: map {view.name!r} lacks the attribute {key!r}")
    names, units_all = tuple(a["gain_names"]), tuple(a["gain_units"])
    gains = np.array(a["gains"], dtype=float).reshape(-1)
    axes = tuple(view.axes)
    rob = []
    for ax in axes:
        k = f"robustness_{ax}"
        keys = [f"{k}_{r}_{e}" for r in ("certified", "stable")
                for e in ("inside", "down", "up", "down_relative", "up_relative")]  # fmt: skip
        if not all(x in a for x in [*keys, f"{k}_extent"]):
            rob = []
            break
        edges = {
            r: EdgeDistance(bool(a[f"{k}_{r}_inside"]), float(a[f"{k}_{r}_down"]),
                            float(a[f"{k}_{r}_up"]), float(a[f"{k}_{r}_down_relative"]),
                            float(a[f"{k}_{r}_up_relative"]))
            for r in ("certified", "stable")
        }  # fmt: skip
        lo, hi = (float(x) for x in np.asarray(a[f"{k}_extent"]).reshape(-1))
        j = names.index(ax)
        rob.append(Robustness(ax, float(gains[j]), units_all[j], (lo, hi), 0, **edges))
    return GainMap(
        axes=axes,
        values=tuple(np.array(view.values[ax], dtype=float) for ax in axes),
        units=tuple(units_all[names.index(ax)] for ax in axes),
        gain_names=names,
        gain_units=units_all,
        gains=gains,
        stability=StabilityRecord.from_values(
            {name: np.array(value) for name, value in view.stability.asdict().items()}
        ),
        robustness=tuple(rob),
        sigma_tol=float(a.get("sigma_tol", 0.0)),
        label=str(a.get("label", "")),
        range_sources=tuple(str(a[f"range_source_{x}"]) for x in axes if f"range_source_{x}" in a),
        framing=_stored_framing(view, tuple(rob)),
        bounds=_stored_bounds(a, axes),
    )


def map_colour(view: cres.MapView) -> str:
    """What a stored map's figure colours: its ``colour`` attribute (``codesign map --colour``).

    Returns
    -------
    str
        ``"region"`` (the default, also for maps without the attribute),
        ``"margin"`` or ``"decay"``.
    """
    colour = str(view.attrs.get("colour", "region"))
    if colour not in ("region", "margin", "decay"):
        raise ResultsError(f"map {view.name!r}: attribute colour must be region, margin or "
                           f"decay, got {colour!r}")  # fmt: skip
    return colour


def _stored_bounds(a, axes) -> tuple:
    """Per axis, the stored ``gain_bounds_<axis>`` ``(lo, hi)`` or None; ``()`` without any."""
    out = tuple(
        tuple(float(x) for x in np.asarray(a[f"gain_bounds_{x}"]).reshape(-1))
        if f"gain_bounds_{x}" in a else None
        for x in axes
    )  # fmt: skip
    return out if any(b is not None for b in out) else ()


def _stored_framing(view: cres.MapView, rob: tuple) -> FramedRanges | None:
    """The stored map's framing (``frame_*``, ``range_*`` attributes), or None if it has none."""
    a, axes = view.attrs, tuple(view.axes)
    keys = ["frame_region", "frame_fill"]
    keys += [f"range_{k}_{x}" for x in axes for k in ("source", "fallback", "crop")]
    if not all(k in a for k in keys):
        return None
    names = tuple(a["gain_names"])
    return FramedRanges(
        axes=axes,
        ranges=tuple((float(np.min(view.values[x])), float(np.max(view.values[x]))) for x in axes),
        units=tuple(tuple(a["gain_units"])[names.index(x)] for x in axes),
        which=str(a.get("frame_which", a["frame_region"])),
        region=str(a["frame_region"]),
        sources=tuple(str(a[f"range_source_{x}"]) for x in axes),
        fallback=tuple(bool(a[f"range_fallback_{x}"]) for x in axes),
        crop=tuple(float(a[f"range_crop_{x}"]) for x in axes),
        fill=float(a["frame_fill"]),
        margin=float(a.get("frame_margin", math.nan)),
        robustness=rob,
        bounds=_stored_bounds(a, axes),
        clipped=tuple(bool(a.get(f"range_clipped_{x}", False)) for x in axes),
    )


# ---------------------------------------------------------------------------
# sweeps and coverage
# ---------------------------------------------------------------------------


def sweep_values(model, point=None, gain: str = "kpas", n: int = 401) -> np.ndarray:
    """Gain values for a sweep that shows the design's certified interval with room around it.

    The interval's edges come from :func:`codesign.maps.robustness` (the exactly
    stable interval if the criterion does not certify the design). An
    anti-symmetric gain gets ``[−h, h]`` with ``h = 1.5·max(|edges|)``, centred on
    0 so a shift of the interval from the origin shows; a symmetric gain gets the
    interval widened by half its width on each side (cut at 0). Unbounded or
    absent intervals fall back to :func:`codesign.maps.auto_range`.

    Parameters
    ----------
    model : GraspModel or AffineGains
    point : GraspPoint or None
    gain : str
        Gain name.
    n : int
        Number of values, >= 2.

    Returns
    -------
    ndarray (n,)
        Sorted gain values [gain unit].
    """
    if isinstance(n, bool) or not isinstance(n, int) or n < 2:
        raise ModelError(f"sweep_values: n must be an int >= 2, got {n!r}")
    aff = affine_gains(model, point) if point is not None else model
    r = robustness(aff, None, gain, resolution=2001)
    e = r.certified if r.certified.inside else r.stable
    lo, hi = auto_range(aff, gain)
    if e.inside and math.isfinite(e.down) and math.isfinite(e.up) and e.down + e.up > 0:
        a, b = r.value - e.down, r.value + e.up
        if is_antisymmetric(gain):
            h = 1.5 * max(abs(a), abs(b))
            lo, hi = -h, h
        else:
            w = 0.5 * (b - a)
            lo, hi = (max(a - w, 0.0) if a >= 0 else a - w), b + w
    return np.linspace(lo, hi, n)


@dataclass(frozen=True, eq=False)
class CellCoverage:
    """Feasible combinations per dimension cell (Algorithm 6.1, step 4).

    Attributes
    ----------
    scenario : str
        The object, or ``""`` for all objects together (the least count over
        the objects: a cell is feasible for every object iff it is > 0).
    dimension_names, dimension_units : tuple of str
        The design dimensions and their units.
    centres : tuple of ndarray
        Cell centres along each dimension [dimension unit].
    counts : ndarray of int, shape ``cells``
        Feasible (and stored) combinations per cell.
    complete : ndarray of bool, shape ``cells``
        Every work unit of the cell is stored.
    """

    scenario: str
    dimension_names: tuple[str, ...]
    dimension_units: tuple[str, ...]
    centres: tuple[np.ndarray, ...]
    counts: np.ndarray
    complete: np.ndarray

    @property
    def best(self) -> tuple[int, ...]:
        """Index of the cell with the most feasible combinations (the first of ties)."""
        return tuple(int(i) for i in np.unravel_index(int(np.argmax(self.counts)), self.shape))

    @property
    def shape(self) -> tuple[int, ...]:
        """Cells per dimension."""
        return self.counts.shape


def cell_coverage(feasibility: cres.FeasibilityView, scenario: str | None = None) -> CellCoverage:
    """Count the feasible combinations of each dimension cell.

    Parameters
    ----------
    feasibility : codesign.results.FeasibilityView
        ``ResultsFile.feasibility``.
    scenario : str, optional
        One object; default all objects (the least count over them).

    Returns
    -------
    CellCoverage
    """
    tables = feasibility.tables
    if scenario is not None and scenario not in tables:
        raise ResultsError(f"cell_coverage: no object {scenario!r}; have {sorted(tables)}")
    if not tables:
        raise ResultsError("cell_coverage: the feasibility stage has no object tables")
    chosen = [tables[scenario]] if scenario is not None else list(tables.values())
    shape = tuple(int(c) for c in np.asarray(feasibility.cells).reshape(-1))
    counts = np.min(
        [np.sum(np.asarray(t.feasible) & np.asarray(t.done), axis=0) for t in chosen], axis=0
    )
    complete = np.all([np.all(np.asarray(t.done), axis=0) for t in chosen], axis=0)
    edges = [np.asarray(feasibility.edges[n], dtype=float) for n in feasibility.dimension_names]
    return CellCoverage(
        scenario="" if scenario is None else scenario,
        dimension_names=tuple(feasibility.dimension_names),
        dimension_units=tuple(feasibility.dimension_units),
        centres=tuple(0.5 * (e[1:] + e[:-1]) for e in edges),
        counts=counts.astype(np.int64).reshape(shape),
        complete=complete.reshape(shape),
    )


# ---------------------------------------------------------------------------
# the figures
# ---------------------------------------------------------------------------


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", str(name)).strip("_") or "unnamed"


def _formats(formats) -> tuple[str, ...]:
    if isinstance(formats, str):
        formats = (formats,)
    out = tuple(str(f).lower().lstrip(".") for f in formats)
    supported = Figure().canvas.get_supported_filetypes()
    bad = [f for f in out if f not in supported]
    if not out or bad:
        raise ModelError(
            f"write_figures: formats must name image formats of matplotlib "
            f"({', '.join(sorted(supported))}), got {formats!r}"
        )
    return out


def _save(fig: Figure, stem: Path, formats, dpi) -> list[Path]:
    paths = []
    for fmt in formats:
        p = stem.parent / f"{stem.name}.{fmt}"
        fig.savefig(p, dpi=dpi)
        paths.append(p)
    fig.clear()  # plots' figures are not registered with pyplot: nothing else to close
    return paths


def _sweep_gain(names: Sequence[str]) -> str:
    if "kpas" in names:
        return "kpas"
    return next((g for g in names if is_antisymmetric(g)), names[0])


def _coverage_figure(cov: CellCoverage, title: str) -> Figure | None:
    varying = [i for i, n in enumerate(cov.shape) if n > 1]
    if not varying:
        return None  # one cell: nothing to compare
    keep = sorted(sorted(varying, key=lambda i: -cov.shape[i])[:2])
    others = tuple(i for i in range(len(cov.shape)) if i not in keep)
    values = np.max(cov.counts, axis=others) if others else cov.counts
    label = "feasible combinations" if cov.scenario else "feasible combinations, worst object"
    dropped = [cov.dimension_names[i] for i in others if cov.shape[i] > 1]
    if dropped:
        label += f" (best over {', '.join(dropped)})"
    names = [f"{cov.dimension_names[i]} [{cov.dimension_units[i]}]" for i in keep]
    fig = plots.plot_coverage(values, names, [cov.centres[i] for i in keep], value_label=label)
    fig.suptitle(title, fontsize="medium")
    return fig


def _regions_figure(res, feasibility, scenario: str) -> tuple[Figure, str] | None:
    combos = res.combinations.get(scenario)
    table = feasibility.tables[scenario]
    if combos is None or combos.indices.ndim != 2 or combos.indices.shape[1] != 2:
        return None
    if not np.any(table.done):
        return None
    obj = res.objects[scenario]
    cov = cell_coverage(feasibility, scenario)
    best = int(np.ravel_multi_index(cov.best, cov.shape))
    feasible = np.asarray(table.feasible[:, best]) & np.asarray(table.done[:, best])
    n = len(obj.s)
    mask = np.zeros((n, n), dtype=bool)
    idx = np.asarray(combos.indices)
    mask[idx[:, 0], idx[:, 1]] = feasible
    marks = [(*own, f"{d}'s grasp") for d in res.designs
             if res.designs[d].scenario == scenario and (own := design_grasp(res, d))]  # fmt: skip
    fig = plots.plot_regions(obj.s, obj.s, mask, labels=("s₁: pad 1", "s₂: pad 2"), marks=marks)
    parts = [
        f"{d} ∈ [{lo:.3g}, {hi:.3g}] {plots.unit_text(u)}"
        for d, u, n, lo, hi in zip(
            cov.dimension_names,
            cov.dimension_units,
            cov.shape,
            feasibility.cell_lower[best],
            feasibility.cell_upper[best],
            strict=True,
        )
        if n > 1
    ]  # fmt: skip (only the dimensions that tell the cells apart)
    lines = [", ".join(parts[i : i + 2]) for i in range(0, len(parts), 2)] or ["the only cell"]
    title = "\n".join([f"{scenario}: feasible grasps in the best cell", *lines])
    fig.suptitle(title, fontsize="medium")
    return fig, title


@dataclass(frozen=True)
class FigureItem:
    """One figure of the list :func:`write_figures` and the report draw.

    Attributes
    ----------
    stem : str
        File name without the format's suffix (``map_<map>``, ``design_<id>_grasp``, …).
    what : str
        What it shows, for a message when it cannot be drawn.
    draw : callable
        ``draw() -> (Figure, title) | None``: the figure with its title (the report's
        caption), or None when there is nothing to draw.
    """

    stem: str
    what: str
    draw: object


def _titled(fig: Figure, title: str, *, axes: bool = False) -> tuple[Figure, str]:
    """``fig`` with ``title`` on its first axes (``axes``) or as its suptitle."""
    if axes:
        fig.axes[0].set_title(title, fontsize="medium")
    else:
        fig.suptitle(title, fontsize="medium")
    return fig, title


def _map_item(name: str, view) -> FigureItem:
    def draw():
        gmap = gain_map_from_view(view)
        fixed = ", ".join(f"{n} = {v:.4g} {plots.unit_text(u)}" for n, v, u in gmap.fixed_gains)
        where = f"design {view.design}" if view.design else name
        title = f"{where}: {fixed}" if fixed else where
        fig = plots.plot_gain_section(gmap, show_robustness=len(gmap.robustness) == 2,
                                      title=title, colour=map_colour(view))  # fmt: skip
        return fig, title

    return FigureItem(f"map_{_safe(name)}", f"map {name}", draw)


def _region_map_item(res, name: str, view) -> FigureItem:
    def draw():
        design = name.removesuffix("_regions")
        own = design_grasp(res, design) if design in res.designs else None
        marks = [(*own, f"{design}'s grasp")] if own else []
        fig = plots.plot_regions(view.s1, view.s2, view.feasible, marks=marks)
        return _titled(fig, f"grasp regions: {name}", axes=True)

    return FigureItem(f"regions_{_safe(name)}", f"region map {name}", draw)


def _design_items(res, did: str, d, built) -> list[FigureItem]:
    """The grasp, the simulation and the gain sweep of one design (``built()``: its model)."""

    def grasp():
        model, point, shape = built()
        title = (f"design {did}: criterion margin m = {d.margin:.4g}, decay rate σ = "
                 f"{d.decay_rate:.3g} 1/s")  # fmt: skip
        return _titled(plots.plot_grasp(model, point, shape), title, axes=True)

    def simulation():
        sim = d.simulation
        if sim is None or len(sim.t) < 2:
            return None
        model, _, _ = built()
        units = ["m", "m", "rad", *("rad" if j.kind == "revolute" else "m"
                                    for j in model.topology.joints)]  # fmt: skip
        names = [f"{n} [{u}]" for n, u in zip(d.coordinate_names, units, strict=True)]
        lam = np.asarray(d.eigenvalues)
        lam = lam[np.argmax(lam.real)] if lam.size else 0j  # the least-damped mode
        note = sim.reason if sim.verdict == "inconclusive" else ""
        fig = plots.plot_simulation(
            sim.t, np.asarray(sim.q) - np.asarray(d.q), names, sim.rate,
            sim.predicted_rate, sim.verdict, note=note,
            period=2 * np.pi / abs(lam.imag) if lam.imag else None,
        )  # fmt: skip
        return _titled(fig, f"design {did}: nonlinear simulation from a perturbed equilibrium")

    items = [FigureItem(f"design_{_safe(did)}_grasp", f"design {did}'s grasp", grasp),
             FigureItem(f"design_{_safe(did)}_simulation", f"design {did}'s simulation",
                        simulation)]  # fmt: skip
    model, _, _ = built()
    if model.controller.n_gains:
        gain = _sweep_gain(model.controller.gain_names)

        def gain_sweep():
            model, point, _ = built()
            aff = affine_gains(model, point)
            fig = plots.plot_sweep(sweep(aff, None, gain, sweep_values(aff, None, gain)))
            return _titled(fig, f"design {did}: criterion and exact decay rate along {gain}")

        items.append(FigureItem(f"design_{_safe(did)}_sweep_{gain}",
                                f"design {did}'s sweep along {gain}", gain_sweep))  # fmt: skip
    return items


def _served_figure(res, ref) -> tuple[Figure, str]:
    """Each object's margin and decay rate with the refined gripper (``/refinement``)."""
    certified, simulation, designs = [], [], res.designs
    for did in ref.design:
        d = designs.get(str(did)) if str(did) else None
        certified.append(bool(d is not None and d.success and d.certified))
        simulation.append(d.simulation.verdict if d is not None and d.simulation else "")
    served = np.asarray(ref.success, dtype=bool) & np.asarray(certified, dtype=bool)
    n = int(served.sum())
    title = (f"one gripper for {len(served)} objects: {n} served"
             f" ({ref.attrs.get('method', '')})")  # fmt: skip
    fig = plots.plot_served(ref.object, ref.margin, ref.decay_rate, served, simulation,
                            title=title)  # fmt: skip
    return fig, title


def _coverage_item(feas, scenario: str | None) -> FigureItem:
    title = f"coverage: {scenario}" if scenario else "coverage: all objects"

    def draw():
        fig = _coverage_figure(cell_coverage(feas, scenario), title)
        return None if fig is None else (fig, title)

    stem = f"coverage_{_safe(scenario)}" if scenario else "coverage_all_objects"
    return FigureItem(stem, f"coverage of {scenario or 'all objects'}", draw)


def figure_items(res, study_dir=None, *, designs: bool = True):
    """The list of figures of an open results file, in the order they are written.

    Maps, grasp-region maps, then (``designs``) each design's grasp, simulation
    and gain sweep, then the coverage of the dimension cells per object and over
    all objects, then the feasible grasps of the best cell per object. The one
    list of :func:`write_figures` (``codesign plot``) and the report.

    Parameters
    ----------
    res : codesign.results.ResultsFile
        The open file.
    study_dir : path-like, optional
        See :func:`codesign.app.stored.design_point`.
    designs : bool
        Include the figures of the designs (they rebuild each design's model from
        the stored study, which can fail where the study changed).

    Yields
    ------
    FigureItem
    """
    for name, view in res.maps.items():
        if len(view.axes) == 2:  # an N-D grid has no single section to draw
            yield _map_item(name, view)
    for name, view in res.regions.items():
        yield _region_map_item(res, name, view)
    if designs and res.designs:
        study = load_study(res, study_dir)
        models: dict = {}
        for did, d in res.designs.items():
            point = []

            def built(did=did, point=point):
                if not point:
                    point.append(_design_point(res, did, study, models, check=True))
                return point[0]

            yield from _design_items(res, did, d, built)
    ref = res.refinement
    if ref is not None and len(ref.object) > 1:
        yield FigureItem("served_objects", "objects served by the refined gripper",
                         lambda: _served_figure(res, ref))  # fmt: skip
    feas = res.feasibility
    if feas is not None and feas.tables:
        for scenario in feas.tables:
            yield _coverage_item(feas, scenario)
        if len(feas.tables) > 1:
            yield _coverage_item(feas, None)
        for scenario in feas.tables:
            yield FigureItem(f"regions_{_safe(scenario)}", f"grasp regions of {scenario}",
                             lambda sc=scenario: _regions_figure(res, feas, sc))  # fmt: skip


def draw_figures(path, out_dir, formats: Sequence[str] = ("png", "pdf"), *, dpi: int = 150,
                 study_dir=None, designs: bool = True, skipped: list | None = None,
                 warn: bool = True) -> list[tuple[Path, str]]:  # fmt: skip
    """Draw :func:`figure_items` of a results file to image files, with their titles.

    Parameters
    ----------
    path, out_dir, formats, dpi, study_dir
        As for :func:`write_figures`.
    designs : bool
        Include the figures of the designs.
    skipped : list, optional
        When given, a figure that cannot be drawn (a :class:`~codesign.errors.CodesignError`)
        is skipped and ``"<what>: <why>"`` appended here; else the error propagates.
    warn : bool
        Warn when the file is partial.

    Returns
    -------
    list of (Path, str)
        Each file written with its figure's title.
    """
    fmts = _formats(formats)
    if isinstance(dpi, bool) or not isinstance(dpi, int | float) or not dpi > 0:
        raise ModelError(f"write_figures: dpi must be > 0 [dots per inch], got {dpi!r}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written: list[tuple[Path, str]] = []
    with cres.open(path, warn=warn) as res:
        for item in figure_items(res, study_dir, designs=designs):
            try:
                drawn = item.draw()
            except (CodesignError, ValueError) as exc:
                if skipped is None:
                    raise
                skipped.append(f"{item.what}: {' '.join(str(exc).split())}")
                continue
            if drawn is not None:
                fig, title = drawn
                written += [(p, title) for p in _save(fig, out / item.stem, fmts, dpi)]
    return written


def write_figures(
    path, out_dir, formats: Sequence[str] = ("png", "pdf"), *, dpi: int = 150, study_dir=None
) -> list[Path]:
    """Render every stored map, design, coverage and grasp-region map to image files.

    Files (``<name>`` sanitised to ``[A-Za-z0-9._-]``), one per format each, in
    the order of :func:`figure_items` (the list the report draws too):

    - ``map_<map>``: every 2-D map, Figure-2 style (:func:`codesign.plots.plot_gain_section`),
      coloured as its ``colour`` attribute says (:func:`map_colour`);
    - ``regions_<map>``: every stored grasp-region map;
    - ``design_<id>_grasp``: the grasp to scale (:func:`codesign.plots.plot_grasp`);
    - ``design_<id>_simulation``: the stored nonlinear simulation's decay against
      the eigenvalues (:func:`codesign.plots.plot_simulation`);
    - ``design_<id>_sweep_<gain>``: criterion margin and exact decay rate along
      ``kpas`` (or the first anti-symmetric gain) over :func:`sweep_values`;
    - ``coverage_<object>`` and, for several objects, ``coverage_all_objects``:
      feasible combinations per dimension cell (when there is more than one cell);
    - ``regions_<object>``: for two-contact grippers, the feasible grasps of the
      best cell over the two contact positions.

    Parameters
    ----------
    path : str or Path
        The results file (a partial one is plotted too, with a warning).
    out_dir : str or Path
        Folder for the files (created).
    formats : sequence of str
        Image formats of matplotlib, e.g. ``("png", "pdf")``.
    dpi : int
        Resolution of raster formats [dots per inch].
    study_dir : path-like, optional
        See :func:`design_point`.

    Returns
    -------
    list of Path
        The files written, in the order above.
    """
    drawn = draw_figures(path, out_dir, formats, dpi=dpi, study_dir=study_dir)
    return [p for p, _ in drawn]


def publish_headline(figures_dir, out_dir, names: Sequence[str] = HEADLINE) -> Path:
    """Copy a run's headline figures next to the README and record where they came from.

    ``make demo`` calls this on the figures it has just written, so the README
    shows the demo's own result. ``MANIFEST.txt`` in ``out_dir`` lists each file
    with its SHA-256 and the figure of the run it is a copy of.

    Returns
    -------
    Path
        The manifest.
    """
    import hashlib
    import shutil

    src, out = Path(figures_dir), Path(out_dir)
    missing = [n for n in names if not (src / n).is_file()]
    if missing:
        raise ResultsError(f"publish_headline: {src} lacks the figures {missing}")
    out.mkdir(parents=True, exist_ok=True)
    lines = [f"# copies of figures written by `codesign plot` into {src.name}/ (make demo)"]
    for name in names:
        shutil.copyfile(src / name, out / name)
        digest = hashlib.sha256((out / name).read_bytes()).hexdigest()
        lines.append(f"{digest}  {name}  <- {src.name}/{name}")
    manifest = out / "MANIFEST.txt"
    manifest.write_text("\n".join(lines) + "\n")
    return manifest
