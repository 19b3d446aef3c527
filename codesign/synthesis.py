"""Algorithm 6.1 — gripper and controller synthesis over a grid of dimension cells.

MODEL.md §7 (seed 000 §6). For every object (scenario) the boundary is sampled,
the k-combinations of contact samples are enumerated (optionally pre-selected,
seed 003), the contact forces of each combination are distributed
(``min Σ|F_i|²``, :mod:`codesign.forces`; :func:`prepare`), and the co-design NLP
(:mod:`codesign.nlp`) is solved for every (combination, dimension cell) of the
grid. Cells are the Cartesian product of per-dimension intervals; each solve
gets its cell as dimension bounds. The feasibility/margin matrix is then
*intersected* (:func:`intersect`): cells feasible for every object come first,
ranked by the fewest feasible combinations of any object, then the total, then
the worst object's best margin (for one object: most feasible combinations,
ties by margin). The winner is *refined* (:func:`refine`) by a multi-scenario
NLP with shared dimensions (and, optionally, gains), per-scenario joints, gains
and forces, maximising the worst-case margin; every scenario of the refined
design is re-verified from the model (:func:`codesign.nlp.verify`: equilibrium,
limits, eigenvalues, criterion) and by the nonlinear simulation
(:mod:`codesign.simulate`).

Conventions
-----------
- Combinations are **ordered**: row ``(i, j)`` puts sample ``i`` under pad 1 and
  ``j`` under pad 2. For topologies whose pads are not interchangeable both
  orders are distinct grasps; ``ordered=False`` enumerates each set once.
- Boundary coverage of a cell is the fraction of the ``N`` boundary samples that
  appear in at least one feasible combination of the cell. Samples are uniform
  in arc length, so it is the covered fraction of the perimeter to within one
  sample spacing (each sample stands for ``perimeter / N``).
- Work units are chunks of combinations × all cells; :func:`solve_unit` is pure
  and results do not depend on the chunking (warm starts only pass from one
  cell to the next of the *same* combination). A worker gets its NLP from
  :func:`solvers_for`, a per-process cache keyed by the spec's content, so it
  builds it once, not per task.
- Each solve starts from a pad placement found by the batched projected
  Levenberg–Marquardt search of :class:`codesign.planning.ReachSolver` (joints,
  dimensions in the cell and penetrations between the ``f_min`` and ``f_max``
  ones, from a grid of joint starts; the reach search itself starts at the cell
  centre). A (combination, cell) it cannot reach within ``reach_tol`` is recorded
  as ``Unreachable`` without an NLP solve; the others try up to ``attempts``
  distinct placements in turn.
- Statuses in the matrix: IPOPT's return status, ``Verification_Failed``,
  ``Unreachable``, or for combinations that never reached the NLP
  ``Preselect_Rejected`` / ``Force_Infeasible`` (the reason is in ``message``).

Import convention::

    import codesign as cds
    spec = cds.synthesis.SynthesisSpec(topology, law, scenarios, f_min=1.0, f_max=50.0, ...)
    result = cds.synthesis.run_synthesis(spec)
"""

from __future__ import annotations

import copy
import hashlib
import math
import pickle
import time
from collections import Counter, OrderedDict
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from functools import partial

import casadi as ca
import numpy as np

from codesign.contact import ContactLaw
from codesign.errors import ModelError
from codesign.kinematics import Topology
from codesign.model import ContactGeometry, GraspModel, GraspPoint
from codesign.nlp import CodesignNLP, GraspProblem, NLPOptions, build_nlp, verify
from codesign.objects import Boundary
from codesign.planning import (
    STATUS_FORCE,
    STATUS_PRESELECT,
    STATUS_UNREACHABLE,
    CombinationSet,
    ForceStage,
    ObjectScenario,
    ReachTask,
    _frozen,
    _vector,
    body_boundary,
    enumerate_combinations,
    force_stage,
    friction_coefficient,
    pad_radii,
    penetration_bounds,
    reach_solver,
    world_contacts,
)
from codesign.simulate import Simulator

__all__ = [
    "CellRecord",
    "CombinationSet",
    "ForceStage",
    "Intersection",
    "ObjectScenario",
    "RefinedDesign",
    "RefinedScenario",
    "ScenarioStudy",
    "SynthesisResult",
    "SynthesisSpec",
    "SynthesisTimings",
    "SynthesisUnit",
    "enumerate_combinations",
    "force_stage",
    "intersect",
    "prepare",
    "refine",
    "run_synthesis",
    "run_unit",
    "solve_unit",
    "solvers_for",
]


@dataclass(frozen=True, eq=False)
class SynthesisSpec:
    """Everything Algorithm 6.1 needs, frozen and picklable (workers rebuild from it).

    Parameters
    ----------
    topology : Topology
        The gripper topology (k = its number of pads).
    contact_law : ContactLaw
        Material of every contact.
    scenarios : sequence of ObjectScenario
        The objects; one design must serve all of them.
    f_min, f_max : float
        Least normal and greatest total force per contact [N].
    gain_lower, gain_upper : sequence of float
        Finite gain bounds (see :class:`codesign.nlp.GraspProblem`).
    controller : str
        PD structure (``scalar``, ``diagonal``, ``full``).
    friction_margin, torque_limits, clearance, outline_samples, link_samples
        As in :class:`codesign.nlp.GraspProblem` ([-], [N·m or N], [m], count, count).
    options : NLPOptions
        Stability mode, objective, ω0 and IPOPT options of the per-cell NLP.
    dims_lower, dims_upper : sequence of float, optional
        Dimension bounds [m]; default the topology's. Equal bounds fix a dimension.
    cells : sequence of int, optional
        Number of grid cells per dimension (default 1 each).
    samples : int
        Boundary samples N per object.
    k : int, optional
        Contacts per combination; must equal the topology's pads (default).
    ordered : bool
        Enumerate ordered k-tuples (pad i gets the i-th sample); see module notes.
    preselect : bool
        Reject combinations that cannot balance the load in the friction cones
        (:func:`codesign.forces.preselect`) before the force stage.
    chunk_size : int
        Combinations per work unit.
    attempts : int
        NLP starts per (combination, cell): distinct reach placements tried in turn.
    reach_tol : float
        Largest pad-placement residual [m] accepted as reachable.
    refine : bool
        Refine the best cell with the multi-scenario NLP.
    refine_per_object : int
        Feasible combinations per object (best margins first) in the refinement.
    share_gains : bool
        The refinement shares the gains across scenarios (one controller).
    simulate : bool
        Check every refined scenario by the nonlinear simulation.
    """

    topology: Topology
    contact_law: ContactLaw
    scenarios: tuple
    f_min: float
    f_max: float
    gain_lower: tuple
    gain_upper: tuple
    controller: str = "scalar"
    friction_margin: float = 0.9
    torque_limits: tuple | None = None
    clearance: float = 0.0
    outline_samples: int = 32
    link_samples: int = 9
    options: NLPOptions = field(default_factory=NLPOptions)
    dims_lower: tuple | None = None
    dims_upper: tuple | None = None
    cells: tuple | None = None
    samples: int = 36
    k: int | None = None
    ordered: bool = True
    preselect: bool = True
    chunk_size: int = 16
    attempts: int = 3
    reach_tol: float = 1e-5
    refine: bool = True
    refine_per_object: int = 3
    share_gains: bool = True
    simulate: bool = True

    def __post_init__(self):
        owner, topo = "SynthesisSpec", self.topology
        put = partial(object.__setattr__, self)
        scen = tuple(self.scenarios)
        if not scen or not all(isinstance(s, ObjectScenario) for s in scen):
            raise ModelError(f"{owner}: scenarios must be ObjectScenario values, got {scen!r}")
        put("scenarios", scen)
        nd = topo.n_dims
        lo = topo.dimension_lower if self.dims_lower is None else self.dims_lower
        hi = topo.dimension_upper if self.dims_upper is None else self.dims_upper
        lo, hi = (
            _vector(owner, "dims_lower", lo, nd, "m"),
            _vector(owner, "dims_upper", hi, nd, "m"),
        )
        if np.any(lo > hi):
            raise ModelError(f"{owner}: dims_lower must be <= dims_upper, got {lo} and {hi}")
        put("dims_lower", tuple(lo.tolist()))
        put("dims_upper", tuple(hi.tolist()))
        cells = (1,) * nd if self.cells is None else tuple(int(c) for c in self.cells)
        if len(cells) != nd or min(cells, default=1) < 1:
            raise ModelError(f"{owner}: cells must be {nd} integers >= 1, got {self.cells!r}")
        if any(c > 1 and a == b for c, a, b in zip(cells, lo, hi, strict=True)):
            raise ModelError(f"{owner}: a fixed dimension has 1 cell, got cells={cells}")
        put("cells", cells)
        put("gain_lower", tuple(np.asarray(self.gain_lower, dtype=float).ravel().tolist()))
        put("gain_upper", tuple(np.asarray(self.gain_upper, dtype=float).ravel().tolist()))
        if self.k is not None and self.k != topo.n_pads:
            raise ModelError(
                f"{owner}: k must equal the topology's {topo.n_pads} pads, got {self.k}"
            )
        for name, low in (("samples", 3), ("chunk_size", 1), ("attempts", 1),
                          ("refine_per_object", 1)):  # fmt: skip
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise ModelError(f"{owner}: {name} must be an integer >= {low}, got {value!r}")
        if not self.reach_tol > 0:
            raise ModelError(f"{owner}: reach_tol must be > 0 [m], got {self.reach_tol}")
        if not isinstance(self.options, NLPOptions):
            raise ModelError(f"{owner}: options must be NLPOptions, got {self.options!r}")

    @property
    def n_cells(self) -> int:
        """Number of cells of the dimension grid."""
        return int(np.prod(self.cells))

    def cell_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds of every cell, shape (n_cells, n_dims) [m].

        Cell ``c`` is ``np.unravel_index(c, cells)`` of the per-dimension intervals
        (C order: the last dimension varies fastest).
        """
        lo, hi = np.asarray(self.dims_lower), np.asarray(self.dims_upper)
        edges = [np.linspace(a, b, c + 1) for a, b, c in zip(lo, hi, self.cells, strict=True)]
        lower, upper = [], []
        for idx in np.ndindex(*self.cells):
            lower.append([e[i] for e, i in zip(edges, idx, strict=True)])
            upper.append([e[i + 1] for e, i in zip(edges, idx, strict=True)])
        return _frozen(lower), _frozen(upper)

    def problem(self, model: GraspModel | None = None) -> GraspProblem:
        """The :class:`~codesign.nlp.GraspProblem` (builds the model unless given)."""
        model = (
            GraspModel(self.topology, self.contact_law, self.controller) if model is None else model
        )
        return GraspProblem(
            model, self.f_min, self.f_max, np.asarray(self.gain_lower), np.asarray(self.gain_upper),
            friction_margin=self.friction_margin,
            torque_limits=None if self.torque_limits is None else np.asarray(self.torque_limits),
            clearance=self.clearance, outline_samples=self.outline_samples,
            link_samples=self.link_samples,
        )  # fmt: skip

    def key(self) -> str:
        """Content hash of the spec (the worker cache key)."""
        try:
            return hashlib.sha256(pickle.dumps(self)).hexdigest()
        except (pickle.PicklingError, TypeError, AttributeError):
            return f"id-{id(self)}"


# ---------------------------------------------------------------------------
# work units
# ---------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class SynthesisUnit:
    """A chunk of combinations of one object, to be solved in every cell.

    Parameters
    ----------
    scenario : int
        Index of the object in the spec.
    combination_ids : ndarray of int (m,)
        Rows of the object's :class:`CombinationSet`.
    combinations : tuple of Combination
        The NLP inputs (initial penetrations and slopes from the force stage).
    dn_lower, dn_upper : ndarray (m, k)
        Penetration range of the reach search [m] (f_min to f_max).
    cells_lower, cells_upper : ndarray (n_cells, n_dims)
        The dimension cells [m].
    attempts : int
        NLP starts per (combination, cell).
    reach_tol : float
        Accepted pad-placement residual [m].
    """

    scenario: int
    combination_ids: np.ndarray
    combinations: tuple
    dn_lower: np.ndarray
    dn_upper: np.ndarray
    cells_lower: np.ndarray
    cells_upper: np.ndarray
    attempts: int = 3
    reach_tol: float = 1e-5


@dataclass(frozen=True, eq=False)
class CellRecord:
    """Outcome of one (combination, cell) of Algorithm 6.1.

    ``status`` is IPOPT's return status of the last attempt, ``Verification_Failed``
    (see :class:`codesign.nlp.CodesignResult`) or ``Unreachable`` (no NLP solved).
    Arrays are the last attempt's point (NaN when unreachable): ``dims`` [m],
    ``q_g`` [rad or m], ``gains``, ``dn`` [m], ``slopes`` [-], ``f_n``/``f_t`` [N],
    ``tau_star`` [N·m or N]; ``margin`` [-] and ``decay_rate`` [1/s] are the
    numeric re-verification's.
    """

    scenario: int
    combination: int
    cell: int
    success: bool
    status: str
    message: str
    iterations: int
    attempts: int
    solve_time: float
    objective: float
    margin: float
    decay_rate: float
    certified: bool
    reach_residual: float
    dims: np.ndarray
    q_g: np.ndarray
    gains: np.ndarray
    dn: np.ndarray
    slopes: np.ndarray
    f_n: np.ndarray
    f_t: np.ndarray
    tau_star: np.ndarray


def _nan_record(model: GraspModel, **fields) -> CellRecord:
    nan = lambda n: np.full(n, np.nan)  # noqa: E731
    k, ng = model.k, model.n_g
    return CellRecord(
        **fields, success=False, iterations=0, attempts=0, solve_time=0.0, objective=math.nan,
        margin=math.nan, decay_rate=math.nan, certified=False,
        dims=nan(model.topology.n_dims), q_g=nan(ng), gains=nan(model.controller.n_gains),
        dn=nan(k), slopes=nan(k), f_n=nan(k), f_t=nan(k), tau_star=nan(ng),
    )  # fmt: skip


def solve_unit(nlp: CodesignNLP, unit: SynthesisUnit) -> list[CellRecord]:
    """Solve every (combination, cell) of a unit; pure (no state kept between calls).

    The pad placements of all cells of a combination are searched in one batch;
    the cells are then solved in order, and a success passes its gains and slopes
    on to the next cell of the same combination (warm start).
    """
    reach, model = reach_solver(nlp), nlp.problem.model
    lower, upper = unit.cells_lower, unit.cells_upper
    records = []
    for row, (j, comb) in enumerate(zip(unit.combination_ids, unit.combinations, strict=True)):
        points, normals, outline = world_contacts(comb)
        tasks = [
            ReachTask(
                points,
                normals,
                lo,
                hi,
                0.5 * (lo + hi),
                comb.dn,
                unit.dn_lower[row],
                unit.dn_upper[row],
                outline,
            )
            for lo, hi in zip(lower, upper, strict=True)
        ]
        prev = None
        for c, found in enumerate(reach.search_batch(tasks)):
            head = {"scenario": unit.scenario, "combination": int(j), "cell": c}
            best = float(found.residual[0]) if found.residual.size else math.inf
            if not best <= unit.reach_tol:
                records.append(_nan_record(
                    model, **head, status=STATUS_UNREACHABLE, reach_residual=best,
                    message=f"closest pad placement misses by {best * 1e3:.3g} mm",
                ))  # fmt: skip
                continue
            n_try = min(unit.attempts, int(np.sum(found.residual <= unit.reach_tol)))
            iterations, elapsed = 0, 0.0
            for a in range(n_try):
                slopes = comb.slopes if prev is None else prev.slopes
                result = nlp.solve(
                    replace(comb, dn=found.dn[a], slopes=slopes), lower[c], upper[c],
                    dims0=found.dims[a], q_g0=found.q_g[a],
                    gains0=None if prev is None else prev.gains,
                )  # fmt: skip
                iterations, elapsed = iterations + result.iterations, elapsed + result.solve_time
                if result.success:
                    break
            records.append(CellRecord(
                **head, success=result.success, status=result.status, message=result.message,
                iterations=iterations, attempts=a + 1, solve_time=elapsed,
                objective=result.objective, margin=result.margin, decay_rate=result.decay_rate,
                certified=result.certified, reach_residual=best, dims=result.dims,
                q_g=result.q_g, gains=result.gains, dn=result.dn, slopes=result.slopes,
                f_n=result.f_n, f_t=result.f_t, tau_star=result.tau_star,
            ))  # fmt: skip
            if result.success:
                prev = result
    return records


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
            self._margin_nlp = build_nlp(
                self.problem, replace(self.nlp.options, objective="max_margin")
            )
        return self._margin_nlp


_SOLVERS: OrderedDict = OrderedDict()


def solvers_for(spec: SynthesisSpec) -> _Solvers:
    """The model and NLPs of ``spec``, cached per process by :meth:`SynthesisSpec.key`."""
    key = spec.key()
    if key not in _SOLVERS:
        start = time.perf_counter()
        model = GraspModel(spec.topology, spec.contact_law, spec.controller)
        problem = spec.problem(model)
        nlp = build_nlp(problem, spec.options)
        _SOLVERS[key] = _Solvers(model, problem, nlp, time.perf_counter() - start)
        while len(_SOLVERS) > 4:
            _SOLVERS.popitem(last=False)
    _SOLVERS.move_to_end(key)
    return _SOLVERS[key]


def run_unit(spec: SynthesisSpec, unit: SynthesisUnit) -> list[CellRecord]:
    """:func:`solve_unit` with the NLP of this process's cache (for executors)."""
    return solve_unit(solvers_for(spec).nlp, unit)


# ---------------------------------------------------------------------------
# intersection
# ---------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Intersection:
    """Coverage of the dimension cells and the winner (MODEL.md §7 step 4).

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
        _frozen(count, int), _frozen(coverage), _frozen(best), _frozen(common, bool),
        _frozen(order, int), best_cell, reason,
    )  # fmt: skip


# ---------------------------------------------------------------------------
# refinement: one multi-scenario NLP over the best cell
# ---------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class RefinedScenario:
    """One (object, combination) of the refined design, re-verified from the model.

    ``success`` is :func:`codesign.nlp.verify`'s verdict (equilibrium, forces,
    friction, torques, eigenvalues and the criterion); ``simulation`` is the
    nonlinear simulation's verdict (``decays``, ``grows``, ``contact lost``,
    ``slipped``, ``not run`` or ``failed: ...``) with its fitted rate and the
    eigenvalues' rate [1/s].
    """

    scenario: int
    object_name: str
    combination: int
    indices: np.ndarray
    success: bool
    message: str
    margin: float
    decay_rate: float
    certified: bool
    q_g: np.ndarray
    gains: np.ndarray
    dn: np.ndarray
    slopes: np.ndarray
    f_n: np.ndarray
    f_t: np.ndarray
    tau_star: np.ndarray
    point: GraspPoint | None
    simulation: str = "not run"
    simulated_rate: float = math.nan
    predicted_rate: float = math.nan


@dataclass(frozen=True, eq=False)
class RefinedDesign:
    """The refined gripper: shared dimensions for every scenario of the best cell.

    ``method`` says what was solved: ``multi-scenario NLP, shared gains``,
    ``multi-scenario NLP, per-scenario gains`` (one NLP, max worst-case margin) or
    ``common dimensions, re-solved per scenario`` (the fallback when the
    multi-scenario NLP fails: each candidate dims — each scenario's own and the
    cell centre — fixed and every scenario re-solved). ``status`` is IPOPT's
    status of the multi-scenario NLP.
    """

    method: str
    status: str
    message: str
    success: bool
    cell: int
    dims: np.ndarray
    worst_margin: float
    iterations: int
    solve_time: float
    scenarios: tuple


class _Capture:
    """Stands in for the IPOPT solver of a copied NLP to capture one solve's inputs."""

    def __call__(self, **kw):
        self.args = {key: np.asarray(v, dtype=float).ravel() for key, v in kw.items()}
        return {"x": self.args["x0"], "f": 0.0}

    def stats(self):
        return {"success": False, "return_status": "probe", "iter_count": 0}


def _solve_inputs(nlp: CodesignNLP, comb, lo, hi, **start) -> dict:
    """``x0, p, lbx, ubx, lbg, ubg`` that :meth:`CodesignNLP.solve` would pass to IPOPT.

    Uses a shallow copy of the NLP whose solver only records its inputs, so the
    bounds, scalings and slack warm start stay exactly those of ``solve``.
    """
    probe = copy.copy(nlp)
    probe.solver = _Capture()
    probe.solve(comb, lo, hi, **start)
    return probe.solver.args


def _decode(nlp: CodesignNLP, comb, x) -> GraspPoint:
    sl = nlp._slices  # layout of the decision vector (see the report: wants a public hook)
    return GraspPoint(
        q=np.concatenate([comb.pose, x[sl["q_g"]]]), dims=x[sl["dims"]],
        gains=x[sl["gains"]] * nlp._gain_scale, geometry=comb.geometry, slopes=x[sl["slopes"]],
        mass=comb.mass, inertia=comb.inertia, wrench=comb.wrench, gravity=comb.gravity,
    )  # fmt: skip


def _multi_scenario(solvers, combs, starts, lo, hi, share_gains):
    """Max worst-case margin over scenarios with shared dims (and gains): x per scenario."""
    mnlp = solvers.margin_nlp
    sl, oracle = mnlp._slices, mnlp.solver.oracle()
    data = [_solve_inputs(mnlp, c, lo, hi, **st) for c, st in zip(combs, starts, strict=True)]
    xs = [ca.MX.sym(f"x_{r}", mnlp.n_x) for r in range(len(combs))]
    t = ca.MX.sym("t")  # worst-case margin [-] (exact mode: certified σ/ω0)
    shared = [sl["dims"]] + ([sl["gains"]] if share_gains else [])
    g, lbg, ubg = [], [], []
    x0 = [d["x0"].copy() for d in data]
    for part in shared:
        mean = np.mean([x[part] for x in x0], axis=0)
        for x in x0:
            x[part] = mean
    margins = []
    for r, (x, d) in enumerate(zip(xs, data, strict=True)):
        f_r, g_r = oracle(x, ca.DM(d["p"]))
        g += [g_r, f_r + t]  # scenario constraints; margin_r >= t
        lbg += [d["lbg"], [-np.inf]]
        ubg += [d["ubg"], [0.0]]
        margins.append(-float(oracle(ca.DM(np.clip(x0[r], d["lbx"], d["ubx"])), d["p"])[0]))
        for part in shared if r else ():
            g.append(x[part] - xs[0][part])  # shared dimensions (and gains)
            n = part.stop - part.start
            lbg.append(np.zeros(n))
            ubg.append(np.zeros(n))
    ipopt = {"print_level": 0, "sb": "yes", "tol": 1e-8,
             "hessian_approximation": "limited-memory"}  # fmt: skip
    ipopt.update(dict(mnlp.options.ipopt))
    # the criterion margin's supremum 1 is approached, not attained: cap the worst case
    # at T_MAX (a proper KKT point when reachable) and stop on a plateau
    ipopt.update(max_iter=300, acceptable_tol=1e-4, acceptable_iter=10)
    solver = ca.nlpsol("refine", "ipopt", {"x": ca.vertcat(*xs, t), "f": -t, "g": ca.vertcat(*g)},
                       {"ipopt": ipopt, "print_time": False, "error_on_fail": False})  # fmt: skip
    t0 = float(np.clip(min(margins), -1.0, 1.0)) if margins else 0.0
    start = time.perf_counter()
    sol = solver(
        x0=np.concatenate([*[np.clip(x, d["lbx"], d["ubx"]) for x, d in zip(x0, data, strict=True)],
                           [t0]]),
        lbx=np.concatenate([*[d["lbx"] for d in data], [-10.0]]),
        ubx=np.concatenate([*[d["ubx"] for d in data], [T_MAX]]),
        lbg=np.concatenate(lbg), ubg=np.concatenate(ubg),
    )  # fmt: skip
    stats, x = solver.stats(), np.asarray(sol["x"]).ravel()
    n = mnlp.n_x
    return (bool(stats.get("success", False)), str(stats.get("return_status", "unknown")),
            int(stats.get("iter_count", -1)), time.perf_counter() - start,
            [x[r * n : (r + 1) * n] for r in range(len(combs))], float(x[-1]))  # fmt: skip


def _checked(spec, solvers, pick, _comb, point, simulate) -> RefinedScenario:
    """Re-verify a refined grasp from the model and simulate it."""
    s, j, indices = pick
    try:
        ok, why, lin, crit, contacts, tau, _ = verify(solvers.problem, spec.options, point)
    except (RuntimeError, ValueError, np.linalg.LinAlgError) as exc:
        nan = np.full(solvers.model.k, np.nan)
        return RefinedScenario(s, spec.scenarios[s].name, j, indices, False, f"verify raised {exc}",
                               math.nan, math.nan, False, point.q[3:], point.gains, nan,
                               point.slopes, nan, nan, np.full(solvers.model.n_g, np.nan),
                               point)  # fmt: skip
    point = replace(point, tau_star=tau)
    verdict, rate, predicted = "not run", math.nan, math.nan
    if simulate and ok:
        try:
            sim = solvers.simulator.run(point)
            verdict, rate, predicted = sim.verdict, sim.rate, sim.predicted_rate
        except (RuntimeError, ValueError, np.linalg.LinAlgError) as exc:
            verdict = f"failed: {exc}"
    return RefinedScenario(
        s, spec.scenarios[s].name, j, indices, ok, why, float(crit.margin), lin.decay_rate,
        bool(crit.certified), point.q[3:], point.gains, contacts.dn, point.slopes, contacts.f_n,
        contacts.f_t, tau, point, verdict, rate, predicted,
    )  # fmt: skip


T_MAX = 0.999  # cap of the refinement's worst-case margin [-]
_USABLE = ("Solve_Succeeded", "Solved_To_Acceptable_Level", "Maximum_Iterations_Exceeded",
           "Search_Direction_Becomes_Too_Small")  # fmt: skip


def _attempt(spec, solvers, picks, combs, starts, lo, hi, modes=None):
    """Multi-scenario NLP (shared gains first if asked), verified; None if it fails."""
    mnlp, status, iters, elapsed = solvers.margin_nlp, "", 0, 0.0
    for share in modes or ([True, False] if spec.share_gains else [False]):
        _, status, it, dt, xs, _ = _multi_scenario(solvers, combs, starts, lo, hi, share)
        iters, elapsed = iters + it, elapsed + dt
        if status in _USABLE:  # the point is judged by verify(), not by IPOPT's status
            sl = mnlp._slices
            for x in xs:  # decode with exactly the shared values of scenario 0
                x[sl["dims"]] = xs[0][sl["dims"]]
                if share:
                    x[sl["gains"]] = xs[0][sl["gains"]]
            checked = tuple(_checked(spec, solvers, pk, c, _decode(mnlp, c, x), False)
                            for pk, c, x in zip(picks, combs, xs, strict=True))  # fmt: skip
            if all(r.success for r in checked):
                return share, status, iters, elapsed, xs[0][mnlp._slices["dims"]], checked
    return None, status, iters, elapsed, None, None


def refine(spec: SynthesisSpec, studies, cell: int, *, simulate: bool | None = None):
    """Refine a cell: multi-scenario NLPs, then verification of every scenario.

    The scenarios are the cell's feasible combinations, best margins first, up to
    ``refine_per_object`` per object. The multi-scenario NLP is solved first for
    the best combination of every object (the set one design must serve), then
    each further combination is added in turn and kept if the enlarged NLP still
    solves and verifies; the others are listed in the message. If the first NLP
    fails, the fallback fixes common dimensions (each scenario's own, then the
    cell centre) and re-solves every scenario with them.

    Parameters
    ----------
    spec : SynthesisSpec
    studies : sequence of ScenarioStudy
        The per-object results of :func:`run_synthesis`.
    cell : int
        The cell to refine (its bounds bound the shared dimensions).
    simulate : bool, optional
        Override ``spec.simulate``.
    """
    solvers = solvers_for(spec)
    simulate = spec.simulate if simulate is None else simulate
    lower, upper = spec.cell_bounds()
    lo, hi = lower[cell], upper[cell]
    cands = []  # (rank within its object, pick, combination, start)
    for s, st in enumerate(studies):
        rows = np.flatnonzero(st.feasible[:, cell])
        rows = rows[np.argsort(-st.margin[rows, cell], kind="stable")][: spec.refine_per_object]
        for rank, j in enumerate(rows):
            comb = replace(st.combination(spec, j), dn=st.dn[j, cell], slopes=st.slopes[j, cell])
            start = {"dims0": st.dims[j, cell], "q_g0": st.q_g[j, cell],
                     "gains0": st.gains[j, cell]}  # fmt: skip
            cands.append((rank, (s, int(j), st.combinations.indices[j]), comb, start))
    if not cands:
        return RefinedDesign("none", "", f"cell {cell} has no feasible combination", False, cell,
                             np.full(len(lo), np.nan), math.nan, 0, 0.0, ())  # fmt: skip
    base = [c for c in cands if c[0] == 0]
    extra = [c for c in cands if c[0] > 0]
    share, status, iters, elapsed, dims, checked = _attempt(
        spec, solvers, *zip(*[c[1:] for c in base], strict=True), lo, hi
    )  # fmt: skip
    if share is not None:
        kept, dropped = list(base), []
        reach = reach_solver(solvers.nlp)
        for cand in extra:
            # start the candidate where the pads reach it with the current shared dimensions
            pts, nrm, outline = world_contacts(cand[2])
            dn_lo, dn_hi = penetration_bounds(solvers.problem, 1 / np.maximum(
                cand[2].geometry.curvature, 1e-12), pad_radii(solvers.model, dims))  # fmt: skip
            place = reach.search(ReachTask(pts, nrm, dims, dims, dims, cand[2].dn, dn_lo, dn_hi,
                                           outline))  # fmt: skip
            if not place.residual.size or place.residual[0] > 0.05:
                dropped.append(cand[1][:2])
                continue
            new = (cand[0], cand[1], replace(cand[2], dn=place.dn[0]),
                   dict(cand[3], dims0=dims, q_g0=place.q_g[0]))  # fmt: skip
            now = [(c[0], c[1], replace(c[2], dn=r.dn, slopes=r.slopes),
                    {"dims0": dims, "q_g0": r.q_g, "gains0": r.gains})
                   for c, r in zip(kept, checked, strict=True)]  # fmt: skip
            trial = [*now, new]
            res = _attempt(spec, solvers, *zip(*[c[1:] for c in trial], strict=True), lo, hi,
                           modes=[share])  # fmt: skip
            iters, elapsed = iters + res[2], elapsed + res[3]
            if res[0] is None:
                dropped.append(cand[1][:2])
            else:
                kept, (share, status, _, _, dims, checked) = trial, res
        checked = tuple(_checked(spec, solvers, (r.scenario, r.combination, r.indices), None,
                                 r.point, simulate) for r in checked)  # fmt: skip
        method = f"multi-scenario NLP, {'shared' if share else 'per-scenario'} gains"
        message = f"not served (object, combination): {dropped}" if dropped else ""
        return RefinedDesign(method, status, message, all(r.success for r in checked), cell,
                             _frozen(dims), min(r.margin for r in checked), iters, elapsed,
                             checked)  # fmt: skip
    # fallback: common dimensions, each base scenario re-solved with them fixed
    picks, combs, starts = ([c[i] for c in base] for i in (1, 2, 3))
    best = None
    for d in [st["dims0"] for st in starts] + [0.5 * (lo + hi)]:
        results = [solvers.nlp.solve(c, d, d, q_g0=st["q_g0"], gains0=st["gains0"])
                   for c, st in zip(combs, starts, strict=True)]  # fmt: skip
        score = (sum(r.success for r in results),
                 min((r.margin for r in results if r.success), default=-math.inf))  # fmt: skip
        if best is None or score > best[0]:
            best = (score, d, results)
    (n_ok, worst), dims, results = best
    checked = tuple(_checked(spec, solvers, pk, None, r.point, simulate)
                    for pk, r in zip(picks, results, strict=True))  # fmt: skip
    message = (f"multi-scenario NLP failed ({status}); common dimensions serve {n_ok} of"
               f" {len(picks)} scenarios")  # fmt: skip
    return RefinedDesign("common dimensions, re-solved per scenario", status, message,
                         all(r.success for r in checked), cell, _frozen(dims), worst, iters,
                         elapsed, checked)  # fmt: skip


# ---------------------------------------------------------------------------
# results and the driver
# ---------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class ScenarioStudy:
    """Algorithm 6.1's results for one object: combinations, force stage and the matrix.

    Matrix arrays are (m, n_cells[, ...]) over all enumerated combinations;
    combinations rejected before the NLP carry ``Preselect_Rejected`` or
    ``Force_Infeasible`` in every cell (with the force stage's reason in
    ``message``). ``dims`` [m], ``q_g``, ``gains``, ``dn`` [m], ``slopes`` [-],
    ``f_n``/``f_t`` [N] are the solutions (NaN where none), ``margin`` [-] and
    ``decay_rate`` [1/s] their re-verified stability.
    """

    name: str
    boundary: Boundary
    outline_points: np.ndarray
    outline_normals: np.ndarray
    combinations: CombinationSet
    forces: ForceStage
    feasible: np.ndarray
    status: np.ndarray
    message: np.ndarray
    margin: np.ndarray
    decay_rate: np.ndarray
    iterations: np.ndarray
    solve_time: np.ndarray
    dims: np.ndarray
    q_g: np.ndarray
    gains: np.ndarray
    dn: np.ndarray
    slopes: np.ndarray
    f_n: np.ndarray
    f_t: np.ndarray

    def combination(self, spec: SynthesisSpec, j: int):
        """The NLP input of combination ``j`` (force-stage penetrations and slopes)."""
        scen = next(s for s in spec.scenarios if s.name == self.name)
        geometry = ContactGeometry.from_boundary(self.boundary, self.combinations.indices[j])
        return scen.combination(geometry, (self.outline_points, self.outline_normals),
                                self.forces.dn[j], self.forces.slopes[j])  # fmt: skip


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
        units.append(SynthesisUnit(s, _frozen(ids, int), combs, dn_lo.reshape(rows.shape),
                                   dn_hi.reshape(rows.shape), lower, upper, spec.attempts,
                                   spec.reach_tol))  # fmt: skip
    return units


def _study(name, boundary, outline, combos, fs, records, n_cells, model) -> ScenarioStudy:
    m, k, ng, nd = len(combos), model.k, model.n_g, model.topology.n_dims
    arr = lambda *shape: np.full((m, n_cells, *shape), np.nan)  # noqa: E731
    out = {key: arr() for key in ("margin", "decay_rate", "solve_time")}
    out.update(dims=arr(nd), q_g=arr(ng), gains=arr(model.controller.n_gains), dn=arr(k),
               slopes=arr(k), f_n=arr(k), f_t=arr(k))  # fmt: skip
    iterations = np.zeros((m, n_cells), dtype=int)
    feasible = np.zeros((m, n_cells), dtype=bool)
    status = np.repeat(np.where(fs.status == STATUS_PRESELECT, STATUS_PRESELECT, STATUS_FORCE)
                       .astype(object)[:, None], n_cells, axis=1)  # fmt: skip
    message = np.repeat(fs.reason.astype(object)[:, None], n_cells, axis=1)
    for r in records:
        j, c = r.combination, r.cell
        feasible[j, c], status[j, c], message[j, c] = r.success, r.status, r.message
        iterations[j, c] = r.iterations
        for key in out:
            out[key][j, c] = getattr(r, key)
    return ScenarioStudy(
        name, boundary, outline[0], outline[1], combos, fs, _frozen(feasible, bool),
        _frozen(status, str), _frozen(message, str), iterations=_frozen(iterations, int),
        **{key: _frozen(v) for key, v in out.items()},
    )  # fmt: skip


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
        rule = (friction_coefficient(problem), scen.body_wrench(), problem.f_min)
        pre = spec.preselect and problem.f_min <= problem.f_max
        combos = enumerate_combinations(boundary, model.k, ordered=spec.ordered,
                                        preselect=rule if pre else None)  # fmt: skip
        fs = force_stage(boundary, combos, scen, problem, radii)
        out.append((scen.name, boundary, scen.outline(spec.outline_samples), combos, fs))
    return tuple(out)


def run_synthesis(spec: SynthesisSpec, *, progress: Callable | None = None, executor=None):
    """Run Algorithm 6.1 for ``spec``.

    Parameters
    ----------
    spec : SynthesisSpec
    progress : callable, optional
        ``progress(done, total)`` after each unit, counting (combination, cell) pairs.
    executor : callable, optional
        ``executor(function, units) -> iterable of record lists`` (e.g. a process
        pool's ``map``); ``function`` is ``partial(run_unit, spec)``, picklable.
        Default: in this process.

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
    done, records = 0, [[] for _ in spec.scenarios]
    start = time.perf_counter()
    if progress is not None:
        progress(0, total)
    results = (executor(partial(run_unit, spec), units) if executor is not None
               else (solve_unit(solvers.nlp, u) for u in units))  # fmt: skip
    for recs in results:
        for r in recs:
            records[r.scenario].append(r)
        done += len(recs)
        if progress is not None:
            progress(done, total)
    t_nlp = time.perf_counter() - start
    studies = tuple(_study(*prep, records[s], n_cells, model) for s, prep in enumerate(prepared))
    inter = intersect([st.feasible for st in studies],
                      [st.combinations.indices for st in studies],
                      [st.boundary.n for st in studies], [st.margin for st in studies])  # fmt: skip
    refined, start = None, time.perf_counter()
    if spec.refine and inter.best_cell >= 0:
        refined = refine(spec, studies, inter.best_cell)
    t_refine = time.perf_counter() - start
    message = inter.reason
    if inter.best_cell < 0:
        counts = Counter(v for st in studies for v in st.status.ravel().tolist())
        why = Counter(v for st in studies for v in st.message.ravel().tolist() if v)
        message += ": " + "; ".join(f"{n} x {key}" for key, n in counts.most_common())
        if why:
            message += f" (reasons: {'; '.join(w for w, _ in why.most_common(3))})"
    elif refined is not None and not refined.success:
        message = f"refinement failed: {refined.message or refined.status}"
    return SynthesisResult(
        spec, studies, lower, upper, inter, inter.best_cell, refined,
        inter.best_cell >= 0 and (refined is None or refined.success), message, done,
        SynthesisTimings(solvers.build_time, t_force, t_nlp, t_refine, time.perf_counter() - t_all),
    )  # fmt: skip
