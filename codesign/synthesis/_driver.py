"""Results and the driver of Algorithm 6.1: :func:`prepare` and :func:`run_synthesis`
(private; re-exported by :mod:`codesign.synthesis`).

Import convention::

    import codesign as cds
    from codesign.synthesis import SynthesisSpec, run_synthesis
"""

from __future__ import annotations

import sys
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, make_dataclass

import numpy as np

from codesign._util import frozen
from codesign.model import ContactGeometry
from codesign.objects import Boundary
from codesign.parallel import Executor, SerialExecutor
from codesign.scenario import (
    STATUS_FORCE,
    STATUS_PRESELECT,
    CombinationSet,
    ForceStage,
    body_boundary,
    enumerate_combinations,
    force_stage,
    pad_radii,
    penetration_bounds,
)
from codesign.synthesis._cells import (
    Intersection,
    build_solvers,
    intersect,
    solvers_for,
    unit_task,
)
from codesign.synthesis._refine import RefinedDesign
from codesign.synthesis._serve import refine
from codesign.synthesis._spec import CellRecord, SynthesisSpec, SynthesisUnit

# ---------------------------------------------------------------------------
# results and the driver
# ---------------------------------------------------------------------------


def _combination(self, spec: SynthesisSpec, j: int):
    """The NLP input of combination ``j`` (force-stage penetrations and slopes)."""
    scen = next(s for s in spec.scenarios if s.name == self.name)
    geometry = ContactGeometry.from_boundary(self.boundary, self.combinations.indices[j])
    return scen.combination(geometry, (self.outline_points, self.outline_normals),
                            self.forces.dn[j], self.forces.slopes[j])  # fmt: skip


ScenarioStudy = make_dataclass(
    "ScenarioStudy",
    [("name", str), ("boundary", Boundary), ("outline_points", np.ndarray),
     ("outline_normals", np.ndarray), ("combinations", CombinationSet), ("forces", ForceStage),
     *((column, np.ndarray) for column, *_ in CellRecord.columns())],
    namespace={"combination": _combination, "__module__": __name__, "__doc__": """\
Algorithm 6.1's results for one object: combinations, force stage and the matrix.

The matrix has one read-only array (m, n_cells[, ...]) over all enumerated
combinations per field of the work unit's record
(:class:`~codesign.synthesis.CellRecord`, named by its
:meth:`~codesign.synthesis.CellRecord.columns`: ``success`` is ``feasible``):
``feasible``, ``status``, ``message``, ``iterations``, ``attempts``,
``solve_time`` [s], ``objective``, ``margin`` [-], ``decay_rate`` [1/s] (the
solutions' re-verified stability), ``certified``, ``reach_residual`` [m], and
the points ``dims`` [m], ``q_g``, ``gains``, ``dn`` [m], ``slopes`` [-],
``f_n``/``f_t`` [N], ``tau_star`` (NaN where none). Combinations rejected
before the NLP carry ``Preselect_Rejected`` or ``Force_Infeasible`` in every
cell (with the force stage's reason in ``message``). ``combination(spec, j)``
is the NLP input of combination ``j`` (force-stage penetrations and slopes).
"""},
    frozen=True,
    eq=False,
)  # fmt: skip


@dataclass(frozen=True)
class SynthesisTimings:
    """Wall times [s] of a synthesis run (``nlp``: all units; ``build``: model + NLP)."""

    build: float
    force_stage: float
    nlp: float
    refine: float
    total: float


@dataclass(frozen=True, eq=False)
class SynthesisResult:
    """Everything a synthesis run produced (ready for HDF5 and plots).

    Parameters
    ----------
    spec : SynthesisSpec
    studies : tuple of ScenarioStudy
        One per object.
    cells_lower, cells_upper : ndarray (n_cells, n_dims)
        The cells [m].
    intersection : Intersection
        Coverage, common cells and the ranking.
    best_cell : int
        The winning cell, -1 if none.
    refined : RefinedDesign or None
        The refined design (None when not refined).
    success : bool
        A best cell exists and (when refined) every refined scenario verified.
    message : str
        What went wrong, if anything.
    n_solves : int
        (combination, cell) pairs that reached the NLP stage.
    timings : SynthesisTimings
    """

    spec: SynthesisSpec
    studies: tuple
    cells_lower: np.ndarray
    cells_upper: np.ndarray
    intersection: Intersection
    best_cell: int
    refined: RefinedDesign | None
    success: bool
    message: str
    n_solves: int
    timings: SynthesisTimings


def _units(spec, s, boundary, combos, fs, outline, problem, radii, lower, upper):
    todo = np.flatnonzero(fs.feasible)
    scen = spec.scenarios[s]
    units = []
    for start in range(0, todo.size, spec.chunk_size):
        ids = todo[start : start + spec.chunk_size]
        rows = combos.indices[ids]
        dn_lo, dn_hi = penetration_bounds(problem, boundary.rho[rows].ravel(),
                                          np.tile(radii, len(ids)))  # fmt: skip
        combs = tuple(
            scen.combination(ContactGeometry.from_boundary(boundary, r), outline, fs.dn[j],
                             fs.slopes[j])
            for j, r in zip(ids, rows, strict=True)
        )  # fmt: skip
        units.append(SynthesisUnit(s, frozen(ids, int), combs, dn_lo.reshape(rows.shape),
                                   dn_hi.reshape(rows.shape), lower, upper, spec.policy,
                                   spec.reach_tol))  # fmt: skip
    return units


def _study(name, boundary, outline, combos, fs, records, n_cells, model) -> ScenarioStudy:
    m = len(combos)
    head = {"scenario": 0, "combination": 0, "cell": 0}
    blank = CellRecord.unsolved(model, head, status="", message="", reach_residual=np.nan)
    # (an unsolved record of the model gives the vectors' sizes)
    empty = {"bool": lambda: np.zeros((m, n_cells), dtype=bool),
             "int": lambda: np.zeros((m, n_cells), dtype=int),
             "float": lambda: np.full((m, n_cells), np.nan),
             "str": lambda: np.full((m, n_cells), "", dtype=object)}  # fmt: skip
    columns = CellRecord.columns()
    out = {column: (np.full((m, n_cells, len(getattr(blank, attr))), np.nan) if kind == "vector"
                    else empty[kind]()) for column, attr, kind, _ in columns}  # fmt: skip
    rejected = np.where(fs.status == STATUS_PRESELECT, STATUS_PRESELECT, STATUS_FORCE)
    out["status"][:] = rejected.astype(object)[:, None]
    out["message"][:] = fs.reason.astype(object)[:, None]
    for r in records:
        for column, attr, _, _ in columns:
            value = getattr(r, attr)
            if value is not None:
                out[column][r.combination, r.cell] = value
    dtype = {"bool": bool, "int": int, "float": float, "str": str, "vector": float}
    matrix = {column: frozen(out[column], dtype[kind]) for column, _, kind, _ in columns}
    return ScenarioStudy(name, boundary, outline[0], outline[1], combos, fs, **matrix)


def _largest_cell(inter: Intersection, n_objects: int) -> int:
    """Where no cell is feasible for every object: the cell with a feasible combination
    for the most objects, at least two (the intersection's ranking breaks ties); -1
    if no cell has two."""
    reached = np.sum(np.asarray(inter.count) > 0, axis=0)
    most = int(reached.max()) if reached.size else 0
    if n_objects < 2 or most < 2:
        return -1
    return next(int(c) for c in inter.order if reached[c] == most)


def prepare(spec: SynthesisSpec) -> tuple:
    """Steps 1–2 of Algorithm 6.1 for every object (deterministic, cheap).

    Returns
    -------
    tuple of (name, boundary, outline, CombinationSet, ForceStage)
        Per object: body-frame boundary samples, the clearance outline (points,
        normals), the enumerated (pre-selected) combinations and the force stage.
        With ``f_min > f_max`` the pre-selection is skipped so that every
        combination carries the force stage's reason ``f_min > f_max``.
    """
    solvers = solvers_for(spec)
    model, problem = solvers.model, solvers.problem
    radii, out = pad_radii(model), []
    for scen in spec.scenarios:
        boundary = body_boundary(scen, spec.samples)
        rule = (problem.friction_cone(), scen.body_wrench(), problem.f_min)
        pre = spec.preselect and problem.f_min <= problem.f_max
        combos = enumerate_combinations(boundary, model.k, ordered=spec.ordered,
                                        preselect=rule if pre else None)  # fmt: skip
        fs = force_stage(boundary, combos, scen, problem, radii)
        out.append((scen.name, boundary, scen.outline(spec.outline_samples), combos, fs))
    return tuple(out)


def run_synthesis(
    spec: SynthesisSpec,
    *,
    progress: Callable[[str, int, int], None] | None = None,
    executor: Executor | None = None,
    stored: Callable[[SynthesisUnit], list | None] | None = None,
    on_unit: Callable[[list], None] | None = None,
    on_log: Callable[[str], None] | None = None,
):
    """Run Algorithm 6.1 for ``spec``.

    Parameters
    ----------
    spec : SynthesisSpec
    progress : callable, optional
        ``progress(stage, done, total)``: stage ``"solve"`` counts (combination,
        cell) pairs as units finish (the only count of them), ``"refine"`` 0/1
        then 1/1.
    executor : codesign.parallel.Executor, optional
        Where the work units run (a process pool, Dask); default this process.
        Workers build the solvers once each (:func:`solvers_for`). The
        refinement tries its further combinations on it too (:func:`refine`).
    stored : callable, optional
        ``stored(unit) -> records or None``: records of a unit already done (a
        resumed run); such units are not solved again.
    on_unit : callable, optional
        ``on_unit(records)`` as each *solved* unit finishes (e.g. to write it).
    on_log : callable, optional
        ``on_log(text)`` with what the solvers printed while a unit ran (CasADi's
        and IPOPT's warnings); without it the text is printed to stderr.

    Returns
    -------
    SynthesisResult
        Never raises for an infeasible study: ``success`` is False and ``message``
        says why.
    """
    t_all = time.perf_counter()
    solvers = solvers_for(spec)
    model, problem = solvers.model, solvers.problem
    lower, upper = spec.cell_bounds()
    n_cells = lower.shape[0]
    start = time.perf_counter()
    prepared, units, radii = prepare(spec), [], pad_radii(model)
    for s, (_, boundary, outline, combos, fs) in enumerate(prepared):
        units += _units(spec, s, boundary, combos, fs, outline, problem, radii, lower, upper)
    t_force = time.perf_counter() - start
    total = sum(len(u.combination_ids) for u in units) * n_cells
    count, records = [0], [[] for _ in spec.scenarios]
    start = time.perf_counter()

    def collect(recs) -> None:
        for r in recs:
            records[r.scenario].append(r)
        count[0] += len(recs)
        if progress is not None:
            progress("solve", count[0], total)

    pending = []
    for unit in units:
        done = stored(unit) if stored is not None else None
        if done is None:
            pending.append(unit)
        else:
            collect(done)
    if progress is not None and count[0] == 0:
        progress("solve", 0, total)

    def finished(_index: int, out) -> None:
        if on_unit is not None:
            on_unit(out.records)
        if out.log:
            (on_log or (lambda text: print(text, end="", file=sys.stderr)))(out.log)
        collect(out.records)

    if executor is None:
        executor = SerialExecutor()
    executor.map_units(unit_task, pending, setup=build_solvers, setup_args=(spec,),
                       on_result=finished)  # fmt: skip
    t_nlp = time.perf_counter() - start
    studies = tuple(_study(*prep, records[s], n_cells, model) for s, prep in enumerate(prepared))
    inter = intersect([st.feasible for st in studies],
                      [st.combinations.indices for st in studies],
                      [st.boundary.n for st in studies], [st.margin for st in studies])  # fmt: skip
    refined, start = None, time.perf_counter()
    cell = inter.best_cell if inter.best_cell >= 0 else _largest_cell(inter, len(studies))
    if spec.refine and cell >= 0:
        if progress is not None:
            progress("refine", 0, 1)
        refined = refine(spec, studies, cell, executor=executor, on_log=on_log)
        if progress is not None:
            progress("refine", 1, 1)
    t_refine = time.perf_counter() - start
    message = inter.reason
    if inter.best_cell < 0 and refined is not None:
        n_ok = sum(c.success for c in refined.scenarios)
        message += (f"; the gripper refined in cell {cell}, which the most objects reach,"
                    f" serves {n_ok} of {len(studies)}")  # fmt: skip
        if refined.message:
            message += f" ({refined.message})"
    elif inter.best_cell < 0:
        counts = Counter(v for st in studies for v in st.status.ravel().tolist())
        why = Counter(v for st in studies for v in st.message.ravel().tolist() if v)
        message += ": " + "; ".join(f"{n} x {key}" for key, n in counts.most_common())
        if why:
            message += f" (reasons: {'; '.join(w for w, _ in why.most_common(3))})"
    elif refined is not None and not refined.success:
        message = f"refinement failed: {refined.message or refined.status}"
    return SynthesisResult(
        spec, studies, lower, upper, inter, inter.best_cell, refined,
        inter.best_cell >= 0 and (refined is None or refined.success), message, count[0],
        SynthesisTimings(solvers.build_time, t_force, t_nlp, t_refine, time.perf_counter() - t_all),
    )  # fmt: skip
