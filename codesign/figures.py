"""Figures and stability maps from a results file: the glue behind ``codesign plot`` and ``map``.

A results file (:mod:`codesign.results`, layout in ``results/README.md``) holds
the verbatim study TOML, the objects, the feasibility tables, the designs and
the maps. This module works from the file alone:

- :func:`design_point` rebuilds a stored design as model inputs — the
  :class:`~codesign.model.GraspModel` from the study TOML (topology, contact
  law, controller), the :class:`~codesign.model.GraspPoint` from the design
  group (dimensions, ``q*``, gains, loading slopes, contact points, normals and
  curvature, ``τ*``) and the object group (mass, inertia, wrench, gravity) —
  and checks that its linearisation reproduces the stored ``D``, ``Kp``, ``Kd``
  and equilibrium residual;
- :func:`compute_map` computes a further gain section through a stored design
  (:func:`codesign.maps.gain_section`) and appends it to ``/maps/<name>``;
- :func:`write_figures` renders everything stored with :mod:`codesign.plots`:
  every 2-D map (Figure-2 style), every design (the grasp to scale and a sweep
  of the criterion against the eigenvalues along ``kpas``), the coverage of the
  dimension cells and, for two-contact grippers, the grasp-region maps.

A complete results file is closed to :class:`~codesign.results.ResultsWriter`
(it refuses to write, and ``resume`` refuses complete files), so
:func:`compute_map` appends the map with h5py itself, in exactly the layout of
``ResultsWriter.write_map`` (axes as HDF5 dimension scales, a ``units``
attribute on every dataset); the file's ``status`` is left as it is.

Import convention::

    import codesign as cds
    from codesign import figures

    model, point, shape = figures.design_point("results/whole_arm_ellipse.h5", "best")
    figures.compute_map("results/whole_arm_ellipse.h5", "best", axes=("kps", "kpas"))
    paths = figures.write_figures("results/whole_arm_ellipse.h5", "results/figures")
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np
from matplotlib.figure import Figure

from codesign import plots
from codesign import results as cres
from codesign import study as cstudy
from codesign.maps import (
    EdgeDistance,
    GainMap,
    Robustness,
    affine_gains,
    auto_range,
    gain_section,
    is_antisymmetric,
    robustness,
    sweep,
)
from codesign.model import ContactGeometry, GraspModel, GraspPoint

__all__ = [
    "CellCoverage",
    "cell_coverage",
    "compute_map",
    "compute_region_map",
    "design_point",
    "gain_map_from_view",
    "sweep_values",
    "write_figures",
]

_REL_TOL = 1e-8
"""Relative tolerance of the rebuilt D, Kp, Kd against the stored ones [-]."""
_COMPRESS_ABOVE = 4096  # as codesign.results: larger arrays are chunked and gzip-compressed


# ---------------------------------------------------------------------------
# a stored design as model inputs
# ---------------------------------------------------------------------------


def _load_study(res: cres.ResultsFile, study_dir) -> cstudy.Study:
    text = res.study_toml
    if not isinstance(text, str) or not text.strip():
        raise ValueError(
            f"{res.path}: the root attribute study_toml is empty; the model cannot be rebuilt"
        )
    base = Path.cwd() if study_dir is None else Path(study_dir)
    return cstudy.loads(text, source=f"{res.path} (study_toml)", base_dir=base)


def _model_for(study: cstudy.Study, controller: str, cache: dict | None = None) -> GraspModel:
    if cache is not None and controller in cache:
        return cache[controller]
    model = GraspModel(study.topology, study.contact.build_law(), controller)
    if cache is not None:
        cache[controller] = model
    return model


def _relative_error(new: np.ndarray, stored: np.ndarray) -> float:
    scale = float(np.linalg.norm(stored))
    return float(np.linalg.norm(new - stored)) / (scale if scale > 0 else 1.0)


def _check_rebuilt(model: GraspModel, point: GraspPoint, d, path) -> None:
    """The rebuilt point's linearisation must reproduce the stored one."""
    lin = model.linearize(point)
    why = "the study TOML or codesign changed since the file was written"
    for name in ("D", "Kp", "Kd"):
        err = _relative_error(getattr(lin, name), np.asarray(getattr(d, name)))
        if not err <= _REL_TOL:
            raise ValueError(
                f"design_point: design {d.id!r} of {path}: {name} rebuilt from the file differs "
                f"from the stored {name} by {err:.2e} (relative, tolerance {_REL_TOL:g}); {why}"
            )
    stored = np.asarray(d.equilibrium_residual, dtype=float)
    ok = np.isfinite(stored) & np.isfinite(lin.residual)
    forces = np.asarray(d.contacts.force, dtype=float)
    scale = max(1.0, float(np.nanmax(np.abs(forces), initial=0.0)))
    diff = float(np.max(np.abs(lin.residual[ok] - stored[ok]), initial=0.0))
    if not diff <= _REL_TOL * scale:
        raise ValueError(
            f"design_point: design {d.id!r} of {path}: the equilibrium residual rebuilt from the "
            f"file differs from the stored one by {diff:.2e} N or N·m (object loads: "
            f"/object/{d.scenario or '?'} or the study's [loads]); {why}"
        )


def _object_spec(study: cstudy.Study, scenario: str):
    if scenario:
        return next((o for o in study.objects if o.name == scenario), None)
    return study.objects[0] if len(study.objects) == 1 else None


def _design_point(res, design_id, study, model_cache: dict, check: bool):
    key = str(design_id)
    designs = res.designs
    if key not in designs:
        raise ValueError(
            f"design_point: {res.path} has no design {key!r}; its designs are {sorted(designs)}"
        )
    d = designs[key]
    model = _model_for(study, d.controller, model_cache)
    topo = model.topology
    if d.topology != topo.name:
        raise ValueError(
            f"design_point: design {key!r} was solved with topology {d.topology!r}, the study "
            f"TOML of {res.path} builds {topo.name!r}"
        )
    for what, stored, built in (
        ("dimension_names", tuple(d.dimension_names), topo.dimension_names),
        ("gain_names", tuple(d.gain_names), model.controller.gain_names),
    ):
        if stored != tuple(built):
            raise ValueError(
                f"design_point: design {key!r} stores {what} {stored}, the rebuilt model has "
                f"{tuple(built)}"
            )
    c = d.contacts
    geometry = ContactGeometry(
        points=c.sample_point, normals=c.sample_normal, curvature=c.curvature
    )
    objects = res.objects
    obj = objects.get(d.scenario) if d.scenario else None
    if obj is None and not d.scenario and len(objects) == 1:
        obj = next(iter(objects.values()))
    if obj is not None:
        mass, inertia = float(obj.mass), float(obj.inertia)
        wrench, gravity = np.asarray(obj.wrench), np.asarray(obj.gravity)
    else:  # no object group: D = diag(m, m, I_B, D_g) and the study's loads
        loads = study.loads
        mass, inertia = float(d.D[0, 0]), float(d.D[2, 2])
        wrench = np.array([*loads.force, loads.moment])
        gravity = np.array(loads.gravity_vector)
    tau = np.asarray(d.tau_star, dtype=float)
    point = GraspPoint(
        q=d.q, dims=d.dims, gains=d.gains, geometry=geometry, slopes=c.c, mass=mass,
        inertia=inertia, tau_star=tau if np.all(np.isfinite(tau)) else None, wrench=wrench,
        gravity=gravity,
    )  # fmt: skip
    if check:
        _check_rebuilt(model, point, d, res.path)
    spec = _object_spec(study, d.scenario)
    shape = spec.build_shape() if spec is not None else None
    return model, point, shape


def design_point(results_file, design_id, *, study_dir=None, check: bool = True):
    """Rebuild a stored design's model and grasp point from the results file alone.

    The model comes from the study TOML stored in the file (topology with its
    options, contact law, the design's controller structure); the point from
    ``/designs/<id>`` (``dims``, ``q``, ``gains``, ``tau_star``, and per
    contact the boundary sample the combination chose — ``sample_point``,
    ``sample_normal`` in the body frame — its ``curvature`` and the loading
    slope ``c``) and ``/object/<scenario>`` (mass, inertia, wrench, gravity;
    without that group: ``D``'s diagonal and the study's ``[loads]``).

    Parameters
    ----------
    results_file : str, Path or codesign.results.ResultsFile
        The file (an open one is not closed).
    design_id : str or int
        Group name under ``/designs``.
    study_dir : path-like, optional
        Directory the study's relative paths (a topology module, a contour CSV)
        are resolved against; default the current directory. The file does not
        record where the study file was.
    check : bool
        Linearise the rebuilt point and require ``D``, ``Kp``, ``Kd`` to match
        the stored ones to 1e-8 (relative) and the equilibrium residual to
        1e-8 of the largest contact force [N].

    Returns
    -------
    model : codesign.model.GraspModel
    point : codesign.model.GraspPoint
    shape : codesign.objects.Shape or None
        The object's shape (its own frame; the centroid is the body origin), or
        None when the study does not name the design's object.

    Raises
    ------
    ValueError
        No such design, an empty study TOML, a topology/controller/name mismatch,
        or a rebuilt linearisation that differs from the stored one.
    codesign.errors.StudyError
        The stored study TOML does not load (e.g. a relative path without
        ``study_dir``).
    """
    if isinstance(results_file, cres.ResultsFile):
        return _design_point(results_file, design_id, _load_study(results_file, study_dir), {},
                             check)  # fmt: skip
    with cres.open(results_file, warn=False) as res:
        return _design_point(res, design_id, _load_study(res, study_dir), {}, check)


# ---------------------------------------------------------------------------
# maps: compute and append, read back
# ---------------------------------------------------------------------------


def _check_name(what: str, name) -> str:
    text = str(name)
    if not isinstance(name, str | int) or isinstance(name, bool) or not text or "/" in text:
        raise ValueError(f"compute_map: {what} must be a non-empty name without '/', got {name!r}")
    if text in (".", ".."):
        raise ValueError(f"compute_map: {what} must not be {text!r}")
    return text


def _put(group: h5py.Group, name: str, data, units: str) -> h5py.Dataset:
    """A float64 or boolean dataset with a ``units`` attribute (as ``codesign.results``)."""
    arr = np.asarray(data)
    arr = arr.astype(bool) if arr.dtype.kind == "b" else arr.astype(np.float64)
    kwargs = {}
    if arr.size > _COMPRESS_ABOVE:
        kwargs = {"chunks": True, "compression": "gzip", "shuffle": True}
    ds = group.create_dataset(name, data=arr, **kwargs)
    ds.attrs["units"] = "1" if units == "-" else units  # maps write "-", files "1"
    return ds


def _store_map(group: h5py.Group, gain_map: GainMap, design: str) -> None:
    """``ResultsWriter.write_map``'s layout: attributes, axes as dimension scales, values."""
    bundle = gain_map.to_arrays()
    for key, value in bundle.attrs.items():
        group.attrs[key] = list(value) if isinstance(value, tuple | list) else value
    group.attrs["design"] = design
    scales = {}
    for a in bundle.arrays:
        if len(a.dims) == 1 and a.dims[0] == a.name:
            ds = _put(group, a.name, a.data, a.units)
            ds.make_scale(a.name)
            scales[a.name] = ds
    for a in bundle.arrays:
        if a.name not in scales:
            ds = _put(group, a.name, a.data, a.units)
            for i, dim in enumerate(a.dims):
                ds.dims[i].attach_scale(scales[dim])


def compute_map(
    path,
    design_id,
    axes: tuple[str, str] = ("kpas", "kdas"),
    resolution: int = 61,
    span: float = 2.0,
    name: str | None = None,
    *,
    ranges: Sequence[tuple[float, float] | None] | None = None,
    overwrite: bool = False,
    study_dir=None,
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
    span : float
        Half-width of the automatic axis ranges, see :func:`codesign.maps.auto_range`.
    name : str, optional
        Group name; default ``"<design_id>_<axis0>_<axis1>"``.
    ranges : ((lo, hi) or None, (lo, hi) or None), optional
        Explicit axis ranges [gain units]; ``None`` entries use ``auto_range``.
    overwrite : bool
        Replace an existing map of that name; otherwise it is an error.
    study_dir : path-like, optional
        See :func:`design_point`.

    Returns
    -------
    str
        The map's name.

    Raises
    ------
    ValueError
        Unknown design or gain, bad resolution/range, an existing map without
        ``overwrite``, or a design that does not rebuild.
    OSError
        The file cannot be opened for writing (e.g. a run still holds it).
    """
    path = Path(path)
    if isinstance(axes, str) or len(tuple(axes)) != 2:
        raise ValueError(f"compute_map: axes must be two gain names, got {axes!r}")
    axes = tuple(str(a) for a in axes)
    design = _check_name("design_id", design_id)
    name = f"{design}_{axes[0]}_{axes[1]}" if name is None else _check_name("name", name)
    with cres.open(path, warn=False) as res:
        model, point, _ = design_point(res, design, study_dir=study_dir)
        exists = name in res.maps
    if exists and not overwrite:
        raise ValueError(
            f"compute_map: {path} already has a map {name!r}; pass overwrite=True to replace it"
        )
    gmap = gain_section(model, point, axes, ranges=ranges, resolution=resolution, span=span)
    try:
        f = h5py.File(path, "r+")
    except OSError as exc:
        raise OSError(f"compute_map: cannot open {path} for writing: {exc}") from exc
    with f:
        maps = f.require_group("maps")
        if name in maps:
            del maps[name]
        group = maps.create_group(name)
        try:
            _store_map(group, gmap, design)
        except BaseException:
            del maps[name]
            raise
        f.flush()
    return name


def gain_map_from_view(view: cres.MapView) -> GainMap:
    """A stored map as a :class:`codesign.maps.GainMap` (for :func:`codesign.plots`).

    The robustness distances come from the map's ``robustness_*`` attributes; the
    number of samples of their sweeps is not stored, so
    :attr:`codesign.maps.Robustness.resolution` is 0. Maps without those
    attributes get no robustness entries.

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
            raise ValueError(f"gain_map_from_view: map {view.name!r} lacks the attribute {key!r}")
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
        margin=np.array(view.margin, dtype=float),
        certified=np.array(view.certified, dtype=bool),
        decay_rate=np.array(view.decay_rate, dtype=float),
        alpha=np.array(view.alpha, dtype=float),
        beta=np.array(view.beta, dtype=float),
        gamma=np.array(view.gamma, dtype=float),
        delta=np.array(view.delta, dtype=float),
        robustness=tuple(rob),
        sigma_tol=float(a.get("sigma_tol", 0.0)),
        label=str(a.get("label", "")),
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
        raise ValueError(f"sweep_values: n must be an int >= 2, got {n!r}")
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
        raise ValueError(f"cell_coverage: no object {scenario!r}; have {sorted(tables)}")
    if not tables:
        raise ValueError("cell_coverage: the feasibility stage has no object tables")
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
        raise ValueError(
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


def _regions_figure(res, feasibility, scenario: str) -> Figure | None:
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
    fig = plots.plot_regions(obj.s, obj.s, mask, labels=("s₁: pad 1", "s₂: pad 2"))
    parts = [
        f"{d} ∈ [{lo:.3g}, {hi:.3g}] {u}"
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
    fig.suptitle("\n".join([f"{scenario}: feasible grasps in the best cell", *lines]),
                 fontsize="medium")  # fmt: skip
    return fig


def write_figures(
    path, out_dir, formats: Sequence[str] = ("png", "pdf"), *, dpi: int = 150, study_dir=None
) -> list[Path]:
    """Render every stored map, design, coverage and grasp-region map to image files.

    Files (``<name>`` sanitised to ``[A-Za-z0-9._-]``), one per format each:

    - ``map_<map>``: every 2-D map, Figure-2 style (:func:`codesign.plots.plot_gain_section`);
    - ``design_<id>_grasp``: the grasp to scale (:func:`codesign.plots.plot_grasp`);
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
    fmts = _formats(formats)
    if isinstance(dpi, bool) or not isinstance(dpi, int | float) or not dpi > 0:
        raise ValueError(f"write_figures: dpi must be > 0 [dots per inch], got {dpi!r}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    with cres.open(path) as res:
        for name, view in res.maps.items():
            if len(view.axes) != 2:
                continue  # an N-D grid has no single section to draw
            gmap = gain_map_from_view(view)
            fixed = ", ".join(
                f"{n} = {v:.4g} {u.replace('*', '·')}" for n, v, u in gmap.fixed_gains
            )
            where = f"design {view.design}" if view.design else name
            title = f"{where}: {fixed}" if fixed else where
            fig = plots.plot_gain_section(gmap, show_robustness=len(gmap.robustness) == 2,
                                          title=title)  # fmt: skip
            written += _save(fig, out / f"map_{_safe(name)}", fmts, dpi)
        written += _write_region_maps(path, out, fmts, dpi)
        designs = res.designs
        study = _load_study(res, study_dir) if designs else None
        models: dict = {}
        for did, d in designs.items():
            model, point, shape = _design_point(res, did, study, models, check=True)
            fig = plots.plot_grasp(model, point, shape)
            fig.axes[0].set_title(
                f"design {did}: criterion margin m = {d.margin:.3g}, decay rate σ = "
                f"{d.decay_rate:.3g} 1/s",
                fontsize="medium",
            )
            written += _save(fig, out / f"design_{_safe(did)}_grasp", fmts, dpi)
            if model.controller.n_gains:
                gain = _sweep_gain(model.controller.gain_names)
                aff = affine_gains(model, point)
                fig = plots.plot_sweep(sweep(aff, None, gain, sweep_values(aff, None, gain)))
                fig.suptitle(f"design {did}: criterion and exact decay rate along {gain}",
                             fontsize="medium")  # fmt: skip
                written += _save(fig, out / f"design_{_safe(did)}_sweep_{gain}", fmts, dpi)
        feas = res.feasibility
        if feas is not None and feas.tables:
            for scenario in feas.tables:
                fig = _coverage_figure(cell_coverage(feas, scenario), f"coverage: {scenario}")
                if fig is not None:
                    written += _save(fig, out / f"coverage_{_safe(scenario)}", fmts, dpi)
            if len(feas.tables) > 1:
                fig = _coverage_figure(cell_coverage(feas), "coverage: all objects")
                if fig is not None:
                    written += _save(fig, out / "coverage_all_objects", fmts, dpi)
            for scenario in feas.tables:
                fig = _regions_figure(res, feas, scenario)
                if fig is not None:
                    written += _save(fig, out / f"regions_{_safe(scenario)}", fmts, dpi)
    return written


def compute_region_map(path, design_id, samples: int = 24, name=None, *, study_dir=None,
                       overwrite: bool = False) -> str:  # fmt: skip
    """Grasp-region map (seed 004) of a stored design's gripper: ``/regions/<name>``.

    Every ordered pair of ``samples`` boundary samples of the design's object is tried
    with the design's dimensions held fixed (:func:`codesign.regions.grasp_region_map`);
    the file's status is left as it is.

    Returns
    -------
    str
        The name the map was stored under (default ``<design>_regions``).
    """
    import h5py

    from codesign.regions import GROUP, grasp_region_map
    from codesign.runner import synthesis_spec
    from codesign.synthesis import solvers_for

    with cres.open(path, warn=False) as res:
        study = _load_study(res, study_dir)
        if str(design_id) not in res.designs:
            raise ValueError(f"{path}: no design {design_id!r}; stored: {list(res.designs)}")
        design = res.designs[str(design_id)]
        scenario_name = design.scenario
    spec = synthesis_spec(study)
    scenario = next((s for s in spec.scenarios if s.name == scenario_name), spec.scenarios[0])
    nlp = solvers_for(spec).nlp
    region = grasp_region_map(nlp, scenario, np.asarray(design.dims, dtype=float), samples=samples)
    name = f"{design_id}_regions" if name is None else str(name)
    with h5py.File(path, "a") as f:
        if overwrite and name in f.get(GROUP, {}):
            del f[GROUP][name]
        region.write(f, name)
    return name


def _write_region_maps(path, out, fmts, dpi) -> list[Path]:
    """Figures of the stored grasp-region maps (``/regions/<name>``)."""
    import h5py

    from codesign.regions import GROUP

    written: list[Path] = []
    with h5py.File(path, "r") as f:
        for name, g in f[GROUP].items() if GROUP in f else ():
            s1, s2 = g["s1"][()], g["s2"][()]
            fig = plots.plot_regions(s1, s2, np.asarray(g["feasible"][()], dtype=bool))
            fig.axes[0].set_title(f"grasp regions: {name}")
            written += _save(fig, out / f"regions_{_safe(name)}", fmts, dpi)
    return written
