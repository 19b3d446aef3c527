"""The refinement's driver: which objects one gripper serves, and the largest subset
when not all can be (private; re-exported by :mod:`codesign.synthesis`).

:func:`refine` solves the multi-scenario NLP of :mod:`codesign.synthesis._refine`
over every object's best combination of the cell, adds further combinations one
at a time, and, where that NLP fails, falls back to the largest subset of objects
one gripper serves (:func:`_largest_subset`). Every object gets a verdict.

Import convention::

    import codesign as cds
    from codesign.synthesis import refine
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, replace

import numpy as np

from codesign._util import frozen
from codesign.nlp import Verification
from codesign.synthesis._cells import build_solvers, solvers_for
from codesign.synthesis._refine import (
    FALLBACK_OBJECTIVE,
    RefinedDesign,
    RefinedScenario,
    _active_terms,
    _attempt,
    _objective,
    _simulated,
    _Trial,
    _with_placement,
    trial_unit,
)
from codesign.synthesis._spec import SynthesisSpec

# ---------------------------------------------------------------------------
# the refinement: every object's best combination, then the further ones
# ---------------------------------------------------------------------------


def _ranked(spec, st, cell: int) -> np.ndarray:
    """An object's feasible combinations of ``cell``, best margins first, at most
    ``refine_per_object``."""
    rows = np.flatnonzero(st.feasible[:, cell])
    return rows[np.argsort(-st.margin[rows, cell], kind="stable")][: spec.refine_per_object]


def _absent(solvers, st, s: int, cell: int) -> RefinedScenario:
    """The verdict of an object with no feasible combination in ``cell``: not served."""
    record = Verification.failed(solvers.model, None, f"no feasible combination in cell {cell}")
    return RefinedScenario(s, st.name, -1, np.zeros(0, dtype=int), record)


def _not_served(cases) -> str:
    """``"not served: name: why; …"`` for the cases that did not verify (empty if none)."""
    bad = [c for c in cases if not c.success]
    return ("not served: " + "; ".join(f"{c.object_name}: {c.message}" for c in bad)) if bad else ""


def refine(spec: SynthesisSpec, studies, cell: int, *, simulate: bool | None = None,
           executor=None, on_log=None):  # fmt: skip
    """Refine a cell: multi-scenario NLPs, then verification of every scenario.

    The scenarios are the cell's feasible combinations, best margins first, up to
    ``refine_per_object`` per object. The multi-scenario NLP is solved first for
    the best combination of every object (the set one design must serve), then
    each further combination is added in turn and kept if the enlarged NLP still
    solves and verifies; the others are listed in the message. If the first NLP
    fails, the fallback serves the largest subset of objects it can find
    (:func:`_largest_subset`). An object with no feasible combination in the
    cell is not served, with that reason.

    Each multi-scenario NLP is solved in two stages (:data:`OBJECTIVE`): first the
    worst-case criterion margin up to :data:`T_MAX`; then, holding that margin, the
    mean Σ|F|²/(k f_min²) plus ``TIE_WEIGHT`` times the tie-break
    (:meth:`codesign.nlp.CodesignNLP.regularizer`), whose optimum is a point: the
    design does not depend on the start, the worker count or the order units
    finished in. The returned design records the objective and its active terms.

    Parameters
    ----------
    spec : SynthesisSpec
    studies : sequence of ScenarioStudy
        The per-object results of :func:`run_synthesis`.
    cell : int
        The cell to refine (its bounds bound the shared dimensions).
    simulate : bool, optional
        Override ``spec.simulate``.
    executor : codesign.parallel.Executor, optional
        With several workers, the further combinations are tried a few at a
        time in parallel (:func:`trial_unit`), with the outcome of the serial
        order; default in this process.
    on_log : callable, optional
        ``on_log(text)`` with what the solvers printed while trying them (default
        stderr).

    Returns
    -------
    RefinedDesign
        One :class:`RefinedScenario` per served combination and one per object it
        does not serve (with the reason), in the objects' order; ``success`` when
        every object is served.
    """
    solvers = solvers_for(spec)
    simulate = spec.simulate if simulate is None else simulate
    lower, upper = spec.cell_bounds()
    lo, hi = lower[cell], upper[cell]
    cands = []  # (rank within its object, pick, combination, start)
    for s, st in enumerate(studies):
        for rank, j in enumerate(_ranked(spec, st, cell)):
            at_force_stage = st.combination(spec, j)
            comb = replace(at_force_stage, dn=st.dn[j, cell], slopes=st.slopes[j, cell])
            start = {"dims0": st.dims[j, cell], "q_g0": st.q_g[j, cell],
                     "gains0": st.gains[j, cell]}  # fmt: skip
            pick = (s, int(j), st.combinations.indices[j], at_force_stage)
            cands.append((rank, pick, comb, start))
    absent = tuple(_absent(solvers, st, s, cell) for s, st in enumerate(studies)
                   if not st.feasible[:, cell].any())  # fmt: skip
    if not cands:
        return RefinedDesign("none", "", f"cell {cell} has no feasible combination", False, cell,
                             np.full(len(lo), np.nan), math.nan, 0, 0.0, absent)  # fmt: skip
    base = [c for c in cands if c[0] == 0]
    extra = [c for c in cands if c[0] > 0]
    share, status, iters, elapsed, dims, checked = _attempt(
        spec, solvers, *zip(*[c[1:] for c in base], strict=True), lo, hi
    )  # fmt: skip
    if share is None:
        return _largest_subset(spec, solvers, studies, cell, lo, hi, status, iters, elapsed,
                               simulate)  # fmt: skip
    kept, dropped, pending = list(base), [], list(extra)
    batch = executor.n_workers if executor is not None else 1
    emit = on_log or (lambda text: print(text, end="", file=sys.stderr))
    while pending:
        # each further combination is tried with the kept ones; on a pool the next
        # few are tried at once, as if none before them were kept: the outcomes up
        # to the first kept one are exactly the serial ones, the rest are re-tried
        now = tuple((c[0], c[1], replace(c[2], dn=r.dn, slopes=r.slopes),
                     {"dims0": r.point.dims, "q_g0": r.q_g, "gains0": r.gains})
                    for c, r in zip(kept, checked, strict=True))  # fmt: skip
        trials = [_Trial(spec, cand, now, dims, lo, hi, share) for cand in pending[:batch]]
        if batch > 1:
            outs = executor.map_units(trial_unit, trials, setup=build_solvers,
                                      setup_args=(spec,))  # fmt: skip
        else:
            outs = (trial_unit(solvers, trial) for trial in trials)
        tried = 0
        for cand, out in zip(pending[:batch], outs, strict=False):
            tried += 1
            if out.log:
                emit(out.log)
            res = out.result
            if res is not None:
                iters, elapsed = iters + res[2], elapsed + res[3]
            if res is None or res[0] is None:
                dropped.append(cand[1][:2])
                continue
            kept, (share, status, _, _, dims, checked) = [*now, out.new], res
            break
        pending = pending[tried:]
    checked = tuple(_simulated(solvers, r, simulate) for r in checked)
    cases = tuple(sorted((*checked, *absent), key=lambda c: c.scenario))  # stable: objects' order
    method = f"multi-scenario NLP, {'shared' if share else 'per-scenario'} gains"
    message = "; ".join(m for m in (
        f"not served (object, combination): {dropped}" if dropped else "",
        _not_served(absent),
    ) if m)  # fmt: skip
    worst = min(r.margin for r in checked)
    return RefinedDesign(method, status, message, all(r.success for r in cases), cell,
                         frozen(dims), worst, iters, elapsed, cases, _objective(solvers),
                         _active_terms(spec, solvers, dims, checked, lo, hi, worst,
                                       status))  # fmt: skip


# ---------------------------------------------------------------------------
# the fallback: the largest subset of objects one gripper serves
# ---------------------------------------------------------------------------


def _largest_subset(spec, solvers, studies, cell, lo, hi, status, iters, elapsed, simulate):
    """The gripper that serves the most objects, when the multi-scenario NLP over all fails.

    1. **Common dimensions** (:func:`_common_dimensions`): each object's best
       solutions' dimensions (and the cell centre) are tried as the shared
       dimensions, every object re-solved with them fixed; the candidate that
       serves the most objects wins (the worst margin breaks ties).
    2. **The subset's optimum**: the multi-scenario NLP over the objects served
       there, from those consistent solutions; it is kept when it verifies every
       one of them with a worst margin no smaller than step 1's.
    3. **The others' verdicts**: every object not in the subset is re-solved with
       the final gripper's dimensions fixed (its own gains free) trying each of
       its feasible combinations of the cell; its record says why none verifies
       (IPOPT's status, or "no feasible combination in the cell"). A shared
       controller serves an object only with the shared gains: one that verifies
       only with gains of its own is not served, and says so.
    """
    first = status
    found = _common_dimensions(spec, solvers, studies, cell, lo, hi)
    iters, elapsed = iters + found.iterations, elapsed + found.solve_time
    cases, dims = list(found.cases), found.dims
    served = [i for i, c in enumerate(cases) if c.success]
    method, objective, share = "common dimensions, re-solved per scenario", FALLBACK_OBJECTIVE, None
    if len(served) > 1:  # the subset's own optimum, from these consistent starts
        picks = [(cases[i].scenario, cases[i].combination, cases[i].indices) for i in served]
        combs = [replace(found.combinations[i], dn=cases[i].dn, slopes=cases[i].slopes)
                 for i in served]  # fmt: skip
        starts = [{"dims0": found.dims, "q_g0": cases[i].q_g, "gains0": cases[i].gains}
                  for i in served]  # fmt: skip
        res = _attempt(spec, solvers, picks, combs, starts, lo, hi)
        iters, elapsed = iters + res[2], elapsed + res[3]
        if res[0] is not None and min(r.margin for r in res[5]) >= min(
                cases[i].margin for i in served):  # fmt: skip
            share, status, dims = res[0], res[1], np.asarray(res[4], dtype=float)
            for i, case in zip(served, res[5], strict=True):
                cases[i] = case
            gains = "shared" if share else "per-scenario"
            method = (f"multi-scenario NLP, {gains} gains" if len(served) == len(cases) else
                      f"multi-scenario NLP over the largest subset ({len(served)} of "
                      f"{len(cases)} objects), {gains} gains")  # fmt: skip
            objective = _objective(solvers)
            for i, case in enumerate(cases):  # the others, with this gripper's dimensions
                if i in served or case.combination < 0:
                    continue
                redo, _, it, dt = _solve_object(spec, solvers, studies[case.scenario],
                                                case.scenario, cell, dims, lo, hi)  # fmt: skip
                iters, elapsed = iters + it, elapsed + dt
                if redo.success and share:
                    redo = replace(redo, verification=replace(
                        redo.verification, ok=False, message="verifies with these dimensions "
                        "only with gains of its own, not the shared controller's"))  # fmt: skip
                cases[i] = redo
    cases = tuple(_simulated(solvers, c, simulate) if c.success else c for c in cases)
    n_ok = sum(c.success for c in cases)
    message = "; ".join(m for m in (
        f"the multi-scenario NLP from the cell's solutions failed ({first}); "
        + ("from common dimensions (fixed-dimension solves) it " if share is not None else
           "common dimensions found by fixed-dimension solves ")
        + f"serve{'s' if share is not None else ''} {n_ok} of {len(cases)} objects",
        _not_served(cases),
    ) if m)  # fmt: skip
    ok = [c for c in cases if c.success]
    worst = min((c.margin for c in ok), default=math.nan)
    active = (_active_terms(spec, solvers, dims, ok, lo, hi, worst, status)
              if share is not None else ())  # fmt: skip
    return RefinedDesign(method, status, message, n_ok == len(cases), cell, frozen(dims), worst,
                         iters, elapsed, cases, objective, active)  # fmt: skip


@dataclass(frozen=True, eq=False)
class _CommonDimensions:
    """The outcome of :func:`_common_dimensions` (internal)."""

    dims: np.ndarray
    cases: tuple
    combinations: tuple
    iterations: int
    solve_time: float


def _solve_object(spec, solvers, st, s: int, cell: int, dims, lo, hi):
    """(RefinedScenario or None, combination, iterations, time [s]) of one object with
    the shared dimensions fixed at ``dims``; None when it has no feasible combination."""
    case, comb, iters, elapsed = None, None, 0, 0.0
    d_lo, d_hi = _with_placement(spec, dims, lo, hi)
    for j in _ranked(spec, st, cell):
        comb = replace(st.combination(spec, j), dn=st.dn[j, cell], slopes=st.slopes[j, cell])
        r = solvers.nlp.solve(comb, d_lo, d_hi, dims0=dims, q_g0=st.q_g[j, cell],
                              gains0=st.gains[j, cell])  # fmt: skip
        iters, elapsed = iters + r.iterations, elapsed + r.solve_time
        case = RefinedScenario(s, st.name, int(j), st.combinations.indices[j], r.verification)
        if r.success:
            break
        why = r.message or r.status
        case = replace(case, verification=replace(
            r.verification, ok=False,
            message=f"no feasible combination with these dimensions ({why})"))  # fmt: skip
    if case is None:  # the object has no feasible combination in this cell at all
        case = _absent(solvers, st, s, cell)
    return case, comb, iters, elapsed


def _common_dimensions(spec, solvers, studies, cell, lo, hi) -> _CommonDimensions:
    """Dimensions that serve as many objects as possible, the worst margin breaking ties.

    Candidates are the dimensions of each object's best feasible solutions in the
    cell (``refine_per_object`` per object) and the cell centre. For each, every
    object is re-solved with the shared dimensions fixed (placement dimensions
    free in the cell, :attr:`SynthesisSpec.placement`), trying its feasible
    combinations of the cell best margin first, until one verifies. The first
    candidate that serves every object wins; otherwise the best one. An object
    with no feasible combination in the cell is reported as such.
    """
    ranked = [_ranked(spec, st, cell) for st in studies]
    candidates = [studies[s].dims[j, cell] for s, rows in enumerate(ranked) for j in rows]
    candidates.append(0.5 * (lo + hi))
    iters, elapsed, best = 0, 0.0, None
    for d in candidates:
        cases, combs = [], []
        for s, st in enumerate(studies):
            case, comb, it, dt = _solve_object(spec, solvers, st, s, cell, d, lo, hi)
            iters, elapsed = iters + it, elapsed + dt
            cases.append(case)
            combs.append(comb)
        score = (sum(c.success for c in cases),
                 min((c.margin for c in cases if c.success), default=-math.inf))  # fmt: skip
        if best is None or score > best[0]:
            best = (score, d, tuple(cases), tuple(combs))
        if score[0] == len(studies):
            break
    _, dims, cases, combs = best
    return _CommonDimensions(np.asarray(dims, dtype=float), cases, combs, iters, elapsed)
