"""Work units over the cell grid, the cached solvers and the intersection of the
feasibility matrix (private; re-exported by :mod:`codesign.synthesis`).

Import convention::

    import codesign as cds
    from codesign.synthesis import SynthesisSpec, run_synthesis
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import numpy as np

from codesign._runtime.capture import captured
from codesign._util import frozen
from codesign.model import GraspModel
from codesign.nlp import (
    CodesignNLP,
    GraspProblem,
    build_nlp,
    screen_is_final,
    screen_rejection,
    solve_with_policy,
)
from codesign.parallel import process_state
from codesign.scenario import STATUS_UNREACHABLE, ReachTask, reach_solver, world_contacts
from codesign.stability import Simulator
from codesign.synthesis._spec import CellRecord, SynthesisSpec, SynthesisUnit


def solve_unit(nlp: CodesignNLP, unit: SynthesisUnit) -> list[CellRecord]:
    """Solve every (combination, cell) of a unit; pure (no state kept between calls).

    The pad placements of every (combination, cell) of the unit are searched in
    one batch; each combination's cells are then solved in order, and a success
    passes its gains and slopes on to the next cell of the same combination (warm
    start). Each pair follows the unit's :class:`~codesign.nlp.SolvePolicy`: per
    attempt (the next-best pad placement), the geometry screen, then the full NLP
    within the attempt's iterations; a retry only after a status the policy names.
    """
    reach, model, policy = reach_solver(nlp), nlp.problem.model, unit.policy
    lower, upper = unit.cells_lower, unit.cells_upper
    n_cells, tasks = len(lower), []
    for row, comb in enumerate(unit.combinations):
        points, normals, outline = world_contacts(comb)
        tasks += [ReachTask(points, normals, lo, hi, 0.5 * (lo + hi), comb.dn,
                            unit.dn_lower[row], unit.dn_upper[row], outline)
                  for lo, hi in zip(lower, upper, strict=True)]  # fmt: skip
    # one batched search for the whole unit (each start's search is its own: batching
    # only shares the Python loop)
    searched = reach.search_batch(tasks)
    records = []
    for row, (j, comb) in enumerate(zip(unit.combination_ids, unit.combinations, strict=True)):
        placements = searched[row * n_cells : (row + 1) * n_cells]
        best = [float(f.residual[0]) if f.residual.size else math.inf for f in placements]
        reached = [c for c, b in enumerate(best) if b <= unit.reach_tol]
        union = _union_screen(nlp, policy, comb, placements, reached, lower, upper)
        prev = None
        for c, found in enumerate(placements):
            head = {"scenario": unit.scenario, "combination": int(j), "cell": c}
            if c not in reached:
                records.append(CellRecord.unsolved(
                    model, head, status=STATUS_UNREACHABLE, reach_residual=best[c],
                    message=f"closest pad placement misses by {best[c] * 1e3:.3g} mm",
                ))  # fmt: skip
                continue
            # the union screen's cost is the first reached cell's
            first = union is not None and c == reached[0]
            iterations = union.result.iterations if first else 0
            elapsed = union.result.solve_time if first else 0.0
            if union is not None and union.infeasible:
                records.append(CellRecord.solved(head, union.result, iterations=iterations,
                                                 attempts=1, solve_time=elapsed,
                                                 reach_residual=best[c]))  # fmt: skip
                continue
            n_try = min(policy.attempts, int(np.sum(found.residual <= unit.reach_tol)))
            start = comb if prev is None else replace(comb, slopes=prev.slopes)
            # a cell the union screen's solution lies in passes its own screen
            out = solve_with_policy(nlp, policy, start, (found.dn[:n_try], found.dims[:n_try],
                                    found.q_g[:n_try]), lower[c], upper[c],
                                    gains0=None if prev is None else prev.gains,
                                    screened=union is not None and c in union.cells)  # fmt: skip
            result = out.result
            iterations, elapsed = iterations + out.iterations, elapsed + out.solve_time
            records.append(CellRecord.solved(head, result, iterations=iterations,
                                             attempts=out.attempts, solve_time=elapsed,
                                             reach_residual=best[c]))  # fmt: skip
            if result.success:
                prev = result
    return records


@dataclass(frozen=True, eq=False)
class _UnionScreen:
    """The geometry screen of one combination over the union of its reached cells.

    ``infeasible``: IPOPT found the union's geometry NLP locally infeasible, so
    every reached cell is recorded with ``result`` (``Screen_Infeasible``);
    otherwise ``cells`` are the cells its solution's dimensions lie in (their own
    screen would pass: it is skipped). ``result`` holds the screen's iterations and
    solve time.
    """

    infeasible: bool
    result: object
    cells: tuple


def _union_screen(nlp, policy, comb, placements, reached, lower, upper) -> _UnionScreen | None:
    """Screen a combination once over the box of all its reached cells (a relaxation of each).

    Each cell's geometry NLP is a restriction of this one (its dimension bounds
    lie inside the box), so a local infeasibility here is what every cell's own
    screen would have to find, at the cost of one solve instead of one per cell.
    None when the policy has no screen or union screen, or fewer than two cells
    are reached.
    """
    if not (policy.screen and policy.screen_union and len(reached) >= 2):
        return None
    found = placements[reached[0]]  # start from the first reached cell's best placement
    lo, hi = lower[reached].min(axis=0), upper[reached].max(axis=0)
    screen = nlp.screen(replace(comb, dn=found.dn[0]), lo, hi, dims0=found.dims[0],
                        q_g0=found.q_g[0], max_iter=policy.screen_iter)  # fmt: skip
    if screen_is_final(screen, policy):
        result = screen_rejection(screen, " over the union of the reached cells")
        return _UnionScreen(True, result, ())
    cells = ()
    if screen.status in _CONVERGED:
        dims = np.asarray(screen.verification.dims, dtype=float)
        cells = tuple(c for c in reached
                      if np.all(dims >= lower[c]) and np.all(dims <= upper[c]))  # fmt: skip
    return _UnionScreen(False, screen, cells)


_CONVERGED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


SKEW_FLOOR = 1e-4
"""Smoothing [-] of the refinement NLP's skew-norm bounds
(:func:`codesign.stability.criterion_constraints`): its optimum presses the
anti-symmetric damping to 0, where the unsmoothed bound has a corner."""


@dataclass(eq=False)
class _Solvers:
    """The per-process NLPs of a spec (built once)."""

    model: GraspModel
    problem: GraspProblem
    nlp: CodesignNLP
    build_time: float
    _margin_nlp: CodesignNLP | None = None

    _simulator: Simulator | None = None

    @property
    def simulator(self) -> Simulator:
        """The nonlinear simulator of the model, built on first use."""
        if self._simulator is None:
            self._simulator = Simulator(self.model)
        return self._simulator

    @property
    def margin_nlp(self) -> CodesignNLP:
        """The same NLP maximising the stability margin (refinement), built on first use."""
        if self._margin_nlp is None:
            # only its expressions and layout are used: never compiled
            options = replace(self.nlp.options, objective="max_margin", jit=False)
            self._margin_nlp = CodesignNLP(self.problem, options, skew_floor=SKEW_FLOOR)
        return self._margin_nlp


def build_solvers(spec: SynthesisSpec) -> _Solvers:
    """Build the model and the co-design NLP of ``spec`` (use :func:`solvers_for`).

    A spec that refines gets the refinement's margin NLP built here too (0.1 s on
    the demo study), so that pool workers forked after the parent built its
    solvers hold it as well (:mod:`codesign.parallel`).
    """
    start = time.perf_counter()
    model = GraspModel(spec.topology, spec.contact_law, spec.controller)
    problem = spec.problem(model)
    nlp = build_nlp(problem, spec.options)
    solvers = _Solvers(model, problem, nlp, 0.0)
    if spec.refine:
        solvers.margin_nlp  # noqa: B018 - built now, see above
    solvers.build_time = time.perf_counter() - start
    return solvers


def solvers_for(spec: SynthesisSpec) -> _Solvers:
    """The model and NLPs of ``spec``, built once per process.

    The cache is the executors' own (:func:`codesign.parallel.process_state`),
    keyed by the spec's content: pool and Dask workers that got the spec with
    their units, and the parent, each build it once.
    """
    return process_state(build_solvers, spec)


@dataclass(frozen=True, eq=False)
class UnitOutput:
    """What one work unit returns: its records and what the solvers printed meanwhile.

    ``log`` holds CasADi's and IPOPT's warnings (e.g. "NLP is overconstrained"),
    captured so that they reach the results file's log instead of the terminal.
    """

    records: list
    log: str


def unit_task(solvers: _Solvers, unit: SynthesisUnit) -> UnitOutput:
    """Executor entry point: :func:`solve_unit` with the worker's cached solvers."""
    with captured() as out:
        records = solve_unit(solvers.nlp, unit)
    return UnitOutput(records, out.text)


def run_unit(spec: SynthesisSpec, unit: SynthesisUnit) -> list[CellRecord]:
    """:func:`solve_unit` with the NLP of this process's cache."""
    return solve_unit(solvers_for(spec).nlp, unit)


# ---------------------------------------------------------------------------
# intersection
# ---------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Intersection:
    """Coverage of the dimension cells and the winner (docs/theory/codesign.rst step 4).

    Parameters
    ----------
    count : ndarray of int (n_objects, n_cells)
        Feasible combinations per object and cell.
    coverage : ndarray (n_objects, n_cells)
        Fraction of the N boundary samples in at least one feasible combination [-].
    best_margin : ndarray (n_objects, n_cells)
        Largest margin of a feasible combination (NaN: none) [-].
    common : ndarray of bool (n_cells,)
        Cells feasible for every object.
    order : ndarray of int (n_cells,)
        Cells ranked: common first, then by the fewest feasible combinations of any
        object, the total number, and the worst object's best margin (all descending).
    best_cell : int
        ``order[0]`` if it is common, else -1.
    reason : str
        Why there is no best cell (empty otherwise).
    """

    count: np.ndarray
    coverage: np.ndarray
    best_margin: np.ndarray
    common: np.ndarray
    order: np.ndarray
    best_cell: int
    reason: str


def intersect(feasible, indices, n_samples, margin) -> Intersection:
    """Intersect the feasibility matrices of several objects.

    Parameters
    ----------
    feasible : sequence of ndarray of bool, shape (m_s, n_cells)
        Per object: combination × cell feasibility.
    indices : sequence of ndarray of int, shape (m_s, k)
        Per object: the combinations' sample indices.
    n_samples : sequence of int
        Per object: number of boundary samples N.
    margin : sequence of ndarray, shape (m_s, n_cells)
        Per object: criterion margins [-].
    """
    n_cells = np.asarray(feasible[0]).shape[1]
    n_obj = len(feasible)
    count = np.zeros((n_obj, n_cells), dtype=int)
    coverage = np.zeros((n_obj, n_cells))
    best = np.full((n_obj, n_cells), np.nan)
    for s in range(n_obj):
        f, idx, mar = np.asarray(feasible[s], bool), np.asarray(indices[s]), np.asarray(margin[s])
        count[s] = f.sum(axis=0)
        for c in range(n_cells):
            rows = np.flatnonzero(f[:, c])
            coverage[s, c] = np.unique(idx[rows]).size / n_samples[s]
            if rows.size:
                best[s, c] = np.max(mar[rows, c])
    common = np.all(count > 0, axis=0)
    worst = np.where(common, np.nanmin(np.where(count > 0, best, np.inf), axis=0), -np.inf)
    order = np.lexsort((-worst, -count.sum(axis=0), -count.min(axis=0), ~common))
    best_cell = int(order[0]) if common[order[0]] else -1
    reason = ""
    if best_cell < 0:
        missing = [s for s in range(n_obj) if not np.any(count[s] > 0)]
        reason = (
            f"no feasible combination in any cell for object(s) {missing}"
            if missing
            else "no cell is feasible for every object"
        )
    return Intersection(
        frozen(count, int), frozen(coverage), frozen(best), frozen(common, bool),
        frozen(order, int), best_cell, reason,
    )  # fmt: skip
