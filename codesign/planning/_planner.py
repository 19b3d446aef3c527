"""The grasp planner of Algorithm 6.2: :class:`PlanOptions`, :class:`PlanResult`,
:class:`Planner` and :func:`plan_grasp` (private; re-exported by :mod:`codesign.planning`).

Import convention::

    import codesign as cds
    from codesign.planning import ObjectScenario, Planner, PlanOptions
"""

from __future__ import annotations

import itertools
import math
import time
from collections import Counter, OrderedDict
from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

from codesign import forces
from codesign._util import frozen, vector
from codesign.errors import ModelError
from codesign.model import ContactGeometry
from codesign.nlp import CodesignNLP, CodesignResult, ContactPatch, ContactSearchNLP, SolvePolicy
from codesign.planning._chains import chain_reach, reach_screen
from codesign.planning._stages import chunked_force_stage, frozen_text, rank_grasps, solve_from
from codesign.planning._workspace import pad_workspaces
from codesign.scenario import (
    STATUS_COLLISION,
    STATUS_FORCE,
    STATUS_PRESELECT,
    STATUS_PRUNED,
    STATUS_SKIPPED,
    STATUS_UNREACHABLE,
    CombinationSet,
    ObjectScenario,
    Placements,
    ReachTask,
    body_boundary,
    enumerate_combinations,
    pad_radii,
    penetration_bounds,
    reach_solver,
    total_force,
    world_contacts,
)

# ---------------------------------------------------------------------------
# Algorithm 6.2
# ---------------------------------------------------------------------------


PLAN_MODES = ("discrete", "continuous")
"""Search modes of Algorithm 6.2 (:attr:`PlanOptions.mode`)."""


@dataclass(frozen=True)
class PlanOptions:
    """Search options of :class:`Planner` (Riedel et al.'s (2010) modes).

    Parameters
    ----------
    samples : int
        Boundary samples N.
    mode : {"discrete", "continuous"}
        Samples only, or contact positions as continuous NLP variables along the
        boundary, started from the best discrete grasps (module notes).
    preselect : bool
        Geometric and friction-cone pre-selection before the force stage.
    first_feasible : bool
        Stop at the first grasp (in ascending force-stage order) that meets every limit.
    ordered : bool
        Ordered k-tuples (pad i gets the i-th sample).
    attempts : int
        NLP starts (distinct reach placements) per combination.
    reach_tol : float
        Largest pad-placement residual [m] counted as reachable.
    multistart : int
        Continuous mode: how many of the best discrete grasps start a continuous solve.
    rounds : int
        Continuous mode: most solves per start; a contact that stops at the end of
        its boundary stretch re-centres the stretch there and solves again.
    window : float
        Continuous mode: half-width of each contact's boundary stretch, in sample
        spacings ``1/samples`` (clipped at corners and concave boundary).
    knots : int
        Continuous mode: interpolation knots per stretch.
    bound_tol : float
        Relative tolerance of the force lower bound used to stop the search [-].
    max_solves : int, optional
        Cap on NLP solves (the rest stay ``Not_Evaluated``).
    staged : bool
        True: the whole-arm paper's algorithm literally — penetrations and slopes fixed at the
        force stage's least-force distribution (a success has its combination's
        least force, so the first success in ascending order is the best). False
        (default): the NLP re-optimises the forces too and also finds stable grasps
        whose least-force distribution is not stabilisable; the force stage's
        ``Σ|F|²`` is still a lower bound, so the search stays exact.
    clearance_slack : float
        When the kinematics are determined (free joints and dimensions ≤ 2k
        closure equations, so the placements are isolated) and every placement's
        links cross the object deeper than ``clearance + clearance_slack`` [m] (plus
        twice the penetration range when the forces are free), the combination is
        recorded as ``Collision`` without an NLP solve.
    screen : bool
        Solve each start's geometry NLP first (the co-design NLP without its
        stability constraints, :meth:`~codesign.nlp.CodesignNLP.screen`, a
        relaxation) and skip the full solve of a start it finds locally
        infeasible (recorded ``Screen_Infeasible``; the next start is tried). It
        pays where many combinations that reach the NLP are geometrically
        infeasible (a whole-arm gripper: cold plan 2.5 → 1.9 s, the same best
        grasp) and costs one screen per solved start otherwise (the parallel jaw:
        44 → 63 ms), so it is off by default.
    policy : SolvePolicy, optional
        Solve each combination under this attempt policy, as the synthesis does
        (:func:`codesign.nlp.solve_with_policy`; it replaces ``screen``, and its
        ``attempts`` cap this ``attempts``): the study's ``[solver]`` policy, so a
        pair gets the same verdict in ``run``, ``plan`` and a grasp-region map.
        Default None: every start in turn, each to IPOPT's own ``max_iter``.
    """

    samples: int = 36
    mode: str = "discrete"
    preselect: bool = True
    first_feasible: bool = False
    ordered: bool = True
    attempts: int = 2
    reach_tol: float = 1e-5
    multistart: int = 3
    rounds: int = 4
    bound_tol: float = 1e-6
    max_solves: int | None = None
    staged: bool = False
    clearance_slack: float = 5e-3
    window: float = 0.5
    knots: int = 9
    screen: bool = False
    policy: SolvePolicy | None = None

    def __post_init__(self):
        if self.mode not in PLAN_MODES:
            raise ModelError(f"PlanOptions: mode must be one of {PLAN_MODES}, got {self.mode!r}")
        for name, low in (("samples", 3), ("attempts", 1), ("multistart", 1), ("rounds", 1),
                          ("knots", 2)):  # fmt: skip
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise ModelError(f"PlanOptions: {name} must be an integer >= {low}, got {value!r}")
        if not self.reach_tol > 0:
            raise ModelError(f"PlanOptions: reach_tol must be > 0 [m], got {self.reach_tol}")
        if not 0 < self.window < 0.5 * self.samples:
            raise ModelError(
                f"PlanOptions: window must be in (0, samples/2) sample spacings, got {self.window}"
            )
        if not 0 <= self.bound_tol < 1:
            raise ModelError(f"PlanOptions: bound_tol must be in [0, 1), got {self.bound_tol}")
        if self.policy is not None and not isinstance(self.policy, SolvePolicy):
            raise ModelError(f"PlanOptions: policy must be a SolvePolicy, got {self.policy!r}")


@dataclass(frozen=True, eq=False)
class PlanGrasp:
    """A verified stable grasp.

    Parameters
    ----------
    combination : int
        Row in :attr:`PlanResult.combinations`; -1 for a continuous-mode grasp.
    s : ndarray (k,)
        Arc-length fractions of the contacts [-].
    geometry : ContactGeometry
        Contacts in the body frame.
    total_force : float
        ``Σ|F_i|²`` of the verified grasp [N²].
    force_bound : float
        Force stage's ``Σ|F_i|²`` of the contacts (a lower bound) [N²]; NaN for a
        continuous-mode grasp (its contacts were never force-staged).
    result : CodesignResult
        The NLP's verified solution (joints, gains, forces, margin, decay rate, point).
    """

    combination: int
    s: np.ndarray
    geometry: ContactGeometry
    total_force: float
    force_bound: float
    result: CodesignResult


@dataclass(frozen=True)
class PlanTimings:
    """Wall times of the stages of one plan [s].

    ``preselect`` includes the reach table of a gripper with its pads on
    independent chains (:class:`~codesign.planning.ChainReach`), which screens
    every combination with or without pre-selection.
    """

    sampling: float
    preselect: float
    force_stage: float
    reach: float
    nlp: float
    continuous: float
    total: float


@dataclass(frozen=True, eq=False)
class PlanResult:
    """Outcome of :meth:`Planner.plan`.

    Parameters
    ----------
    success : bool
        A stable grasp within every limit was found.
    reason : str
        Why not (empty on success).
    best : PlanGrasp or None
        The least-force verified grasp.
    ranking : tuple of PlanGrasp
        Every verified grasp found, by ascending total force.
    combinations : ndarray of int (m, k)
        The enumerated combinations (sample indices per pad).
    status : ndarray of str (m,)
        ``Preselect_Rejected``, ``Force_Infeasible``, ``Unreachable``, ``Collision``,
        ``Screen_Infeasible`` (with :attr:`PlanOptions.screen`), IPOPT's status
        (``Solve_Succeeded``, ...), ``Verification_Failed``, ``Pruned_By_Bound`` (its
        force lower bound cannot beat the best grasp) or ``Not_Evaluated``.
    message : ndarray of str (m,)
        Details per combination.
    force_bound, total_force : ndarray (m,)
        Force-stage and verified ``Σ|F_i|²`` [N²] (NaN where none).
    n_solves, n_reach : int
        NLP solves (geometry screens included) and reach searches done.
    mode : str
        Search mode.
    timings : PlanTimings
    """

    success: bool
    reason: str
    best: PlanGrasp | None
    ranking: tuple
    combinations: np.ndarray
    status: np.ndarray
    message: np.ndarray
    force_bound: np.ndarray
    total_force: np.ndarray
    n_solves: int
    n_reach: int
    mode: str
    timings: PlanTimings


@dataclass(frozen=True, eq=False)
class Candidates:
    """The combinations of one object and gripper after pre-selection and the force stage.

    Parameters
    ----------
    boundary : Boundary
        The boundary samples (body frame).
    outline : tuple of ndarray
        Outline points and normals (body frame) of the clearance test.
    indices : ndarray of int (m, k)
        Sample index per pad, one row per combination.
    dims_lower, dims_upper : ndarray (n_dims,)
        The gripper's dimension bounds (equal where fixed) [m].
    dn_lower, dn_upper : ndarray (m, k)
        Penetration ranges of the contacts [m].
    status, message : ndarray of str (m,)
        ``Preselect_Rejected`` or ``Force_Infeasible`` with the reason;
        ``Not_Evaluated`` on the rows the force stage found a distribution for.
    forces : ForceStage
        The force stage of every row (its ``objective`` is a lower bound of the NLP's).
    order : ndarray of int
        The force-feasible rows by ascending force bound.
    timings : tuple of float
        Wall times of sampling, pre-selection and force stage [s].
    """

    boundary: object
    outline: tuple
    indices: np.ndarray
    dims_lower: np.ndarray
    dims_upper: np.ndarray
    dn_lower: np.ndarray
    dn_upper: np.ndarray
    status: np.ndarray
    message: np.ndarray
    forces: object
    order: np.ndarray
    timings: tuple

    def combination(self, scenario: ObjectScenario, row: int):
        """The NLP's :class:`~codesign.nlp.Combination` of ``row`` (force-stage start)."""
        geometry = ContactGeometry.from_boundary(self.boundary, self.indices[row])
        fs = self.forces
        return scenario.combination(geometry, self.outline, fs.dn[row], fs.slopes[row])


@dataclass(frozen=True, eq=False)
class Evaluation:
    """One combination through the reach search and the NLP.

    Parameters
    ----------
    row : int
        Row in :attr:`Candidates.indices`.
    result : CodesignResult or None
        The NLP's last attempt (None: no NLP solved).
    status, message : str
        ``Unreachable``, ``Collision``, IPOPT's status or ``Verification_Failed``.
    """

    row: int
    result: CodesignResult | None
    status: str
    message: str


class Planner:
    """Algorithm 6.2 with one NLP built once (the online algorithm).

    Parameters
    ----------
    nlp : CodesignNLP
        The co-design NLP (objective ``forces`` for the paper's least-force choice).
    options : PlanOptions, optional
    """

    _block = 4  # combinations per batched reach search

    def __init__(self, nlp: CodesignNLP, options: PlanOptions | None = None):
        self.nlp, self.options = nlp, PlanOptions() if options is None else options
        self.problem, self.model = nlp.problem, nlp.problem.model
        self.chains = chain_reach(nlp, self.options.reach_tol)  # pads on independent chains
        self.reach = self.chains or reach_solver(nlp)
        self._ranges: OrderedDict = OrderedDict()  # small LRU caches (online use)
        self._samples: OrderedDict = OrderedDict()
        q, d = ca.SX.sym("q_g", self.model.n_g), ca.SX.sym("dims", self.model.topology.n_dims)
        centres = self.model.kinematics.forward(q_g=q, dims=d)["pad_centres"]
        self._centres = ca.Function("pad_centres", [q, d], [ca.vec(centres)], ["q_g", "dims"],
                                    ["pad_centres"])  # fmt: skip
        self._sliding: ContactSearchNLP | None = None  # continuous mode, built on first use

    @property
    def contact_search(self) -> ContactSearchNLP:
        """The continuous mode's NLP (contacts slide along the boundary), built once."""
        if self._sliding is None:
            self._sliding = ContactSearchNLP(self.problem, self.nlp.options, self.options.knots)
        return self._sliding

    def bounds(self, dims, free=(), free_bounds=None) -> tuple[np.ndarray, np.ndarray]:
        """Dimension bounds of a given gripper: ``dims`` fixed except the ``free`` names.

        ``free_bounds`` maps a free name to ``(lower, upper)`` [m] (default the topology's).
        """
        topo = self.model.topology
        lo = vector("Planner", "dims", dims, topo.n_dims, "m").copy()
        hi = lo.copy()
        for name in free:
            i = topo.dimension_index(name)
            a, b = (free_bounds or {}).get(name, (topo.dimension_lower[i], topo.dimension_upper[i]))
            if not a <= b:
                raise ModelError(f"Planner: free_bounds[{name!r}] must have lower <= upper")
            lo[i], hi[i] = a, b
        return lo, hi

    # ---- cached per gripper / object ----
    def _distance_ranges(self, lo, hi):
        """Pad-pair distance ranges [m] over joints and free dims, or None (not applicable)."""
        key = (lo.tobytes(), hi.tobytes())
        if key in self._ranges:
            return self._ranges[key]
        model, topo = self.model, self.model.topology
        ng, k, free = model.n_g, model.k, np.flatnonzero(hi > lo)
        out = None
        same_radii = np.allclose(pad_radii(model, lo), pad_radii(model, hi))
        if k >= 2 and ng <= 3 and free.size <= 4 and same_radii:
            levels = (41, 41, 15)[ng - 1] if ng else 1
            axes = [np.linspace(max(a, -math.pi), min(b, math.pi), levels)
                    for a, b in zip(topo.joint_lower, topo.joint_upper, strict=True)]  # fmt: skip
            grid = list(itertools.product(*axes))  # [()] for a fixture (no joints)
            q = np.array(grid, dtype=float).reshape(len(grid), ng)
            d_axes = [np.linspace(lo[i], hi[i], 3) if i in free else [lo[i]]
                      for i in range(topo.n_dims)]  # fmt: skip
            d = np.array(list(itertools.product(*d_axes)))
            qq, dd = np.repeat(q, len(d), axis=0), np.tile(d, (len(q), 1))
            c = np.array(self._centres.map(len(qq))(qq.T, dd.T)).T.reshape(len(q), len(d), k, 2)
            pairs = list(itertools.combinations(range(k), 2))
            dist = np.stack([np.linalg.norm(c[:, :, a] - c[:, :, b], axis=-1) for a, b in pairs])
            grid = dist.reshape(len(pairs), *([levels] * ng), len(d))
            err = np.zeros(len(pairs))
            for ax in range(1, ng + 1):  # half the largest step between grid neighbours
                err = np.maximum(err, 0.5 * np.max(np.abs(np.diff(grid, axis=ax)), axis=tuple(
                    range(1, grid.ndim))))  # fmt: skip
            flat = dist.reshape(len(pairs), -1)
            out = (pairs, flat.min(axis=1) - err - 1e-6, flat.max(axis=1) + err + 1e-6)
        self._ranges[key] = out
        if len(self._ranges) > 16:
            self._ranges.popitem(last=False)
        return out

    def _pad_workspaces(self, lo, hi):
        """Sampled reachable set of each pad (:func:`pad_workspaces`), cached per bounds."""
        key = ("pads", lo.tobytes(), hi.tobytes())
        if key not in self._ranges:
            self._ranges[key] = pad_workspaces(self.model, self._centres, lo, hi)
            if len(self._ranges) > 16:
                self._ranges.popitem(last=False)
        return self._ranges[key]

    def _boundary(self, scenario: ObjectScenario, n: int):
        key = (id(scenario), n)
        if key not in self._samples:
            self._samples[key] = (
                scenario,  # keeps id(scenario) alive while cached
                body_boundary(scenario, n),
                scenario.outline(self.problem.outline_samples),
            )
        self._samples.move_to_end(key)
        if len(self._samples) > 8:
            self._samples.popitem(last=False)
        return self._samples[key][1:]

    # ---- one combination ----
    def _reach(self, combs, lo, hi, dn_lo, dn_hi, count, clock) -> list:
        """Placements of several combinations in one batched search (staged: δn fixed)."""
        tasks = []
        for comb, a, b in zip(combs, dn_lo, dn_hi, strict=True):
            points, normals, outline = world_contacts(comb)
            a, b = (comb.dn, comb.dn) if self.options.staged else (a, b)
            tasks.append(
                ReachTask(points, normals, lo, hi, 0.5 * (lo + hi), comb.dn, a, b, outline)
            )
        start = time.perf_counter()
        found = self.reach.search_batch(tasks)
        clock["reach"] += time.perf_counter() - start
        count["reach"] += len(tasks)
        return found

    def verdict(self, comb, found: Placements, lo, hi, dn_lo, dn_hi):
        """Reach and collision verdict of one combination's placements, before the NLP.

        Parameters
        ----------
        comb : Combination
        found : Placements
            The reach search's placements of ``comb`` (reachable ones first).
        lo, hi : ndarray (n_dims,)
            Dimension bounds [m].
        dn_lo, dn_hi : ndarray (k,)
            Penetration ranges [m].

        Returns
        -------
        tuple of (str, str) or int
            ``(Unreachable | Collision, message)``; otherwise the number of
            placements the NLP starts from (``attempts`` at most, ≥ 1).
        """
        opt = self.options
        best = float(found.residual[0]) if found.residual.size else math.inf
        if not best <= opt.reach_tol:
            return STATUS_UNREACHABLE, f"closest pad placement misses by {best * 1e3:.3g} mm"
        ok = found.residual <= opt.reach_tol
        n_free = int(np.sum(hi > lo)) + self.model.n_g  # penetrations: in the slack
        slack = opt.clearance_slack + (0.0 if opt.staged else 2.0 * float(np.max(np.ptp(
            [dn_lo, dn_hi], axis=0))))  # fmt: skip
        deepest = float(np.max(found.clearance[ok]))
        if n_free <= 2 * self.model.k and deepest < self.problem.clearance - slack:
            return STATUS_COLLISION, (
                f"every placement has a link {-deepest * 1e3:.3g} mm inside the object"
            )
        return min(opt.attempts, int(np.sum(ok)))

    def _solve(self, comb, found: Placements, lo, hi, dn_lo, dn_hi, count, clock):
        """Reachability verdict, then the NLP from the best placements."""
        out = self.verdict(comb, found, lo, hi, dn_lo, dn_hi)
        if isinstance(out, tuple):
            return None, *out
        starts = (found.dn[:out], found.dims[:out], found.q_g[:out])
        result = solve_from(self.nlp, comb, starts, lo, hi, self.options.staged, count, clock,
                            screen=self.options.screen, policy=self.options.policy)  # fmt: skip
        return result, result.status, result.message

    def evaluate(self, scenario: ObjectScenario, candidates: Candidates, rows, *,
                 count=None, clock=None, block: int | None = None):  # fmt: skip
        """Reach search and NLP for ``rows`` of ``candidates``, in order (a generator).

        The reach search runs in batches of ``block`` rows (default a few), ahead
        of the NLP solves; stop iterating to stop the work. ``count`` (``reach``, ``solves``) and
        ``clock`` (``reach``, ``nlp`` [s]) are accumulated when given.

        Yields
        ------
        Evaluation
        """
        count = {"reach": 0, "solves": 0} if count is None else count
        clock = {"reach": 0.0, "nlp": 0.0} if clock is None else clock
        c, rows = candidates, np.asarray(rows, dtype=int)
        lo, hi = c.dims_lower, c.dims_upper
        size = self._block if block is None else int(block)
        for first in range(0, rows.size, size):
            batch = rows[first : first + size]
            combs = [c.combination(scenario, int(j)) for j in batch]
            places = self._reach(combs, lo, hi, c.dn_lower[batch], c.dn_upper[batch], count,
                                 clock)  # fmt: skip
            for j, comb, place in zip(batch, combs, places, strict=True):
                result, status, message = self._solve(comb, place, lo, hi, c.dn_lower[j],
                                                      c.dn_upper[j], count, clock)  # fmt: skip
                yield Evaluation(int(j), result, status, message)

    def _search(self, scenario, c: Candidates, status, message, count, clock, first=False,
                keep=1) -> list[PlanGrasp]:  # fmt: skip
        """Solve ``c.order`` (ascending bound) while a bound can still enter the best ``keep``.

        Returns the verified grasps; fills ``status``/``message``.
        """
        opt, order, fs, grasps, top = self.options, c.order, c.forces, [], [math.inf]
        steps = self.evaluate(scenario, c, order, count=count, clock=clock)
        for pos, j in enumerate(order):
            if len(top) >= keep and fs.objective[j] >= top[keep - 1] * (1 - opt.bound_tol):
                status[order[pos:]] = STATUS_PRUNED
                message[order[pos:]] = "force lower bound >= the best verified grasp"
                break
            if opt.max_solves is not None and count["solves"] >= opt.max_solves:
                message[order[pos:]] = "max_solves reached"
                break
            step = next(steps)
            result, status[j], message[j] = step.result, step.status, step.message
            if result is not None and result.success:
                grasp = PlanGrasp(int(j), frozen(c.boundary.s[c.indices[j]]),
                                  result.point.geometry, total_force(result),
                                  float(fs.objective[j]), result)  # fmt: skip
                grasps.append(grasp)
                top = sorted([*top, grasp.total_force])
                if first:
                    message[order[pos + 1 :]] = "stopped at the first feasible grasp"
                    break
        steps.close()
        return grasps

    def _bounds_for(self, rho, radii):
        lo, hi = penetration_bounds(
            self.problem, rho.ravel(), np.broadcast_to(radii, rho.shape).ravel()
        )
        return lo.reshape(rho.shape), hi.reshape(rho.shape)

    def _preselect(self, b, idx, lo, hi, radii, dn_lo, dn_hi, scenario):
        """Mask and reasons of the geometric pre-selection (pad distances, pad workspaces)."""
        m = idx.shape[0]
        kept, reasons = np.ones(m, dtype=bool), np.full(m, "feasible", dtype=object)
        ranges = self._distance_ranges(lo, hi)
        if ranges is not None:
            pairs, d_min, d_max = ranges
            mid = 0.5 * (dn_lo + dn_hi)
            centres = b.points[idx] + (radii - mid)[..., None] * b.normals[idx]
            for p, (a, c) in enumerate(pairs):
                need = np.linalg.norm(centres[:, a] - centres[:, c], axis=1)
                slack = 0.5 * ((dn_hi - dn_lo)[:, a] + (dn_hi - dn_lo)[:, c])
                bad = kept & ((need + slack < d_min[p]) | (need - slack > d_max[p]))
                kept &= ~bad
                reasons[bad] = (
                    f"the gripper cannot place pads {a} and {c} at that distance (its range:"
                    f" [{d_min[p]:.4g}, {d_max[p]:.4g}] m)"
                )
        work = self._pad_workspaces(lo, hi)
        if work is not None:  # each pad on its own must reach its contact
            points, normals = scenario.to_world(b.points[idx], b.normals[idx])
            mid = 0.5 * (dn_lo + dn_hi)
            miss = work.unreachable(points + (radii - mid)[..., None] * normals,
                                    0.5 * (dn_hi - dn_lo))  # fmt: skip
            bad = kept & np.any(miss, axis=1)
            kept &= ~bad
            reasons[bad] = "a pad cannot reach its contact (sampled pad workspace)"
        return kept, reasons

    def plan(self, scenario: ObjectScenario, dims, free=(), free_bounds=None) -> PlanResult:
        """Plan the least-force stable grasp of ``scenario`` with the gripper ``dims``.

        Parameters
        ----------
        scenario : ObjectScenario
            The object (pose from perception), its mass and loads.
        dims : array_like (n_dims,)
            The gripper's dimensions [m].
        free : sequence of str
            Dimension names left free for the NLP (e.g. ``("base_x", "base_y")``).
        free_bounds : mapping, optional
            ``name -> (lower, upper)`` [m] of the free dimensions.

        Returns
        -------
        PlanResult
            Never raises for an infeasible task: ``success`` is False and ``reason``
            says why.
        """
        opt = self.options
        t_all = time.perf_counter()
        clock = {"reach": 0.0, "nlp": 0.0}
        count = {"reach": 0, "solves": 0}
        c = self.candidates(scenario, dims, free, free_bounds)
        status, message = np.array(c.status, dtype=object), np.array(c.message, dtype=object)
        keep = opt.multistart if opt.mode == "continuous" and not opt.first_feasible else 1
        grasps = self._search(scenario, c, status, message, count, clock, opt.first_feasible,
                              keep)  # fmt: skip
        forces_found = np.full(len(c.indices), np.nan)
        for g in grasps:
            forces_found[g.combination] = g.total_force
        start = time.perf_counter()
        if opt.mode == "continuous" and grasps:
            seeds = sorted(grasps, key=lambda g: g.total_force)
            seeds = seeds[: 1 if opt.first_feasible else opt.multistart]
            for seed in seeds:
                grasps += self._slide(scenario, seed, c.dims_lower, c.dims_upper, c.outline,
                                      count, clock)  # fmt: skip
        t_cont = time.perf_counter() - start
        ranking = rank_grasps(grasps, c.order, opt.bound_tol)
        best = ranking[0] if ranking else None
        sampling, preselect, force_time = c.timings
        return PlanResult(
            success=best is not None,
            reason="" if best is not None else _why(status, message),
            best=best, ranking=ranking, combinations=c.indices, status=frozen_text(status),
            message=frozen_text(message), force_bound=c.forces.objective,
            total_force=frozen(forces_found), n_solves=count["solves"],
            n_reach=count["reach"], mode=opt.mode,
            timings=PlanTimings(sampling, preselect, force_time, clock["reach"], clock["nlp"],
                                t_cont, time.perf_counter() - t_all),
        )  # fmt: skip

    def candidates(self, scenario: ObjectScenario, dims, free=(), free_bounds=None, *,
                   stage=None) -> Candidates:  # fmt: skip
        """Sampling, pre-selection and force stage of Algorithm 6.2 (no NLP).

        Same arguments as :meth:`plan`; the samples and the pre-selection are the
        planner's options. ``stage`` is ``run`` of :func:`chunked_force_stage`
        (e.g. the force stage on a process pool); default in this process.

        Notes
        -----
        The friction-cone pre-selection (:func:`codesign.forces.preselect`: can
        forces in the cones with ``f_n ≥ f_min`` balance the load?) is the force
        stage's own first certificate, the same test on the same data: the force
        stage tries its QP first and proves the rows it cannot solve infeasible by
        that test's LP (or closed form for two contacts). So a pre-selecting plan
        force-stages the rows the geometric tests keep and records those the
        cone certificate rejects as ``Preselect_Rejected`` (reason
        :data:`codesign.forces.REASON_CONES`) — the verdicts of testing first,
        without the LP for the rows the QP solves (most of them; the LP costs
        about five times the QP per row).
        """
        opt, model, problem = self.options, self.model, self.problem
        lo, hi = self.bounds(dims, free, free_bounds)
        start = time.perf_counter()
        b, outline = self._boundary(scenario, opt.samples)
        combos = enumerate_combinations(b, model.k, ordered=opt.ordered)
        idx, m = combos.indices, len(combos)
        radii = pad_radii(model, 0.5 * (lo + hi))
        pads = np.arange(model.k)
        n_b = len(b.rho)  # penetration ranges per (sample, pad), then per row
        dn_lo, dn_hi = self._bounds_for(np.broadcast_to(np.asarray(b.rho)[:, None], (n_b, model.k)),
                                        radii)  # fmt: skip
        dn_lo, dn_hi = dn_lo[idx, pads], dn_hi[idx, pads]
        t_sampling = time.perf_counter() - start
        status = np.full(m, STATUS_SKIPPED, dtype=object)
        message = np.full(m, "", dtype=object)
        kept, reasons = np.ones(m, dtype=bool), np.full(m, "feasible", dtype=object)
        start = time.perf_counter()
        screen = self._screen(scenario, b, outline, idx, lo, hi, dn_lo, dn_hi)  # chains' reach
        cones = opt.preselect and m and problem.f_min <= problem.f_max  # else: say f_min > f_max
        if screen is not None and opt.preselect:  # the reach table pre-selects too
            kept = screen.passed.copy()
        if cones:
            rows = np.flatnonzero(kept)
            kept[rows], reasons[rows] = self._preselect(b, idx[rows], lo, hi, radii, dn_lo[rows],
                                                        dn_hi[rows], scenario)  # fmt: skip
        t_pre = time.perf_counter() - start
        start = time.perf_counter()
        fs = chunked_force_stage(b, CombinationSet(idx, kept, tuple(reasons)), scenario, problem,
                                 radii, run=stage)  # fmt: skip
        t_force = time.perf_counter() - start
        if cones:  # the friction-cone test: the force stage's own certificate (Notes)
            out = np.flatnonzero(kept & (np.asarray(fs.reason) == forces.REASON_CONES))
            kept[out], reasons[out] = False, forces.REASON_CONES
            cone = np.zeros(m, dtype=bool)
            cone[out] = True
            fs = replace(fs, status=frozen(np.where(cone, STATUS_PRESELECT, fs.status), str))
        status[~kept], message[~kept] = STATUS_PRESELECT, reasons[~kept]
        bad = kept & ~fs.feasible
        status[bad], message[bad] = STATUS_FORCE, fs.reason[bad]
        passed = np.ones(m, dtype=bool) if screen is None else screen.passed
        if screen is not None:  # unreachable or colliding (pre-selected: not force-staged)
            out = ~passed & (fs.feasible | (status == STATUS_PRESELECT) & opt.preselect)
            status[out], message[out] = screen.status[out], screen.message[out]
        order = np.flatnonzero(fs.feasible & passed)
        order = order[np.argsort(fs.objective[order], kind="stable")]
        return Candidates(b, outline, idx, frozen(lo), frozen(hi), frozen(dn_lo),
                          frozen(dn_hi), frozen_text(status), frozen_text(message), fs,
                          frozen(order, int), (t_sampling, t_pre, t_force))  # fmt: skip

    def _screen(self, scenario, b, outline, idx, lo, hi, dn_lo, dn_hi):
        """Reach and collision verdicts of every row (pads on independent chains), or None."""
        if self.chains is None or not self.chains.separable(lo, hi) or not len(idx):
            return None
        opt = self.options
        return reach_screen(self.chains, scenario, b, outline, idx, lo, hi, dn_lo, dn_hi,
                            tol=opt.reach_tol, clearance=self.problem.clearance,
                            slack=opt.clearance_slack, staged=opt.staged,
                            n_free=int(np.sum(hi > lo)) + self.model.n_g)  # fmt: skip

    def _slide(self, scenario, seed, lo, hi, outline, count, clock) -> list[PlanGrasp]:
        """Continuous mode: the contacts slide along the boundary from ``seed`` (one start).

        Each contact gets a stretch of ``±window`` sample spacings around its
        position; :class:`~codesign.nlp.ContactSearchNLP` moves them, warm-started
        from the starting grasp's solution. A contact that ends at a stretch's end re-centres
        its stretch there and the NLP is solved again; a failed solve is retried on
        stretches half as long (at most ``rounds`` solves in all).
        The result is verified with the shape's exact geometry; if the curve's
        interpolation makes that fail, the ordinary NLP polishes the grasp at the
        exact contacts.
        """
        opt, nlp = self.options, self.contact_search
        half = min(opt.window / opt.samples, 0.49)  # ContactPatch.around needs < 0.5
        s, res, best = np.array(seed.s), seed.result, seed.total_force
        last = None
        for _ in range(opt.rounds):
            try:
                patches = [ContactPatch.around(scenario.shape, scenario.centroid, float(si), half,
                                               opt.knots) for si in s]  # fmt: skip
            except ModelError:
                break  # the start sits next to a corner: no stretch to slide along
            comb = scenario.combination(res.point.geometry, outline, res.dn, res.slopes)
            start = time.perf_counter()
            t0 = [patch.t_of(si) for patch, si in zip(patches, s, strict=True)]  # the start itself
            out = nlp.solve(comb, patches, lo, hi, t0=t0, dims0=res.dims, q_g0=res.q_g,
                            gains0=res.gains)  # fmt: skip
            result = out.result
            count["solves"] += 1
            if result.status == "Verification_Failed":  # polish at the exact contacts
                exact = replace(comb, geometry=result.point.geometry, dn=result.dn,
                                slopes=result.slopes)  # fmt: skip
                result = self.nlp.solve(exact, lo, hi, dims0=result.dims, q_g0=result.q_g,
                                        gains0=result.gains)  # fmt: skip
                count["solves"] += 1
            clock["nlp"] += time.perf_counter() - start
            if not result.success:
                half *= 0.5  # a trust region: retry on a shorter stretch
                continue
            if not total_force(result) < best * (1 - opt.bound_tol):
                break
            s, res, best = np.array(out.s), result, total_force(result)
            last = PlanGrasp(-1, frozen(s), result.point.geometry, best, math.nan, result)
            if not np.any(out.at_edge):
                break  # an interior optimum of every stretch
        return [] if last is None else [last]


def _why(status: np.ndarray, message: np.ndarray) -> str:
    """A one-line account of why no combination gave a grasp."""
    if status.size == 0:
        return "the boundary has no contact candidates for k pads"
    parts = []
    for st, n in Counter(status.tolist()).most_common():
        rows = np.flatnonzero(status == st)
        common = [m for m, _ in Counter(message[rows].tolist()).most_common(2) if m]
        parts.append(f"{n} {st}" + (f" ({'; '.join(common)})" if common else ""))
    return "no stable grasp within the limits: " + "; ".join(parts)


def plan_grasp(nlp: CodesignNLP, scenario: ObjectScenario, dims, free=(), free_bounds=None,
               options: PlanOptions | None = None) -> PlanResult:  # fmt: skip
    """One-shot :meth:`Planner.plan` (build a :class:`Planner` to plan repeatedly)."""
    return Planner(nlp, options).plan(scenario, dims, free, free_bounds)
