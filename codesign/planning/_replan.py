"""Warm re-planning of Algorithm 6.2 between control cycles: :class:`Replanner`,
:class:`PlanState` and :class:`ReplanResult` (private; re-exported by
:mod:`codesign.planning`).

After a plan, the object's pose or its loads drift a little from one control
cycle to the next. :meth:`Replanner.replan` re-solves the previous best grasp's
combination first, its NLP started from the previous primal–dual solution
(:class:`~codesign.nlp.WarmSolver`; pose, mass and loads are NLP parameters, so
nothing is rebuilt and no reach search runs). If that solve converges and the
grasp passes the numeric verification (the same :func:`~codesign.nlp.verify`
from the model as every solve), the grasp is kept; if it fails, or the
object itself changed, a full cold :meth:`Planner.plan` runs instead and its
best grasp becomes the new start.

The warm re-plan is local: it does not revisit the other combinations, so it is
the cold plan's answer as long as the change does not reorder the ranking (a
small change keeps the least-force grasp's combination the least-force one).
With ``guard=True`` it checks that: the new scenario's force stage (a lower
bound of every combination's ``Σ|F_i|²``) runs, and a combination whose bound is
now below the kept grasp's force sends the re-plan to a cold plan, unless the
last plan's reach search found it unreachable or colliding. Call
:meth:`Replanner.plan` again for the global choice after a large change.

Import convention::

    import codesign as cds
    replanner = cds.planning.Replanner(cds.planning.Planner(nlp, options))
    first = replanner.plan(scenario, dims, free=("base_x", "base_y"))   # cold
    moved = replanner.replan(dataclasses.replace(scenario, pose=new_pose))  # warm
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import numpy as np

from codesign._util import frozen
from codesign.errors import ModelError
from codesign.nlp import WarmSolve, warm_solver
from codesign.planning._planner import PlanGrasp, Planner, PlanResult, PlanTimings
from codesign.scenario import (
    STATUS_COLLISION,
    STATUS_SKIPPED,
    STATUS_UNREACHABLE,
    ObjectScenario,
    total_force,
)

__all__ = ["PlanState", "ReplanResult", "Replanner"]


@dataclass(frozen=True, eq=False)
class PlanState:
    """What the next warm re-plan starts from.

    Parameters
    ----------
    scenario : ObjectScenario
        The object as last planned (pose, loads).
    dims : ndarray (n_dims,)
        The gripper's given dimensions [m].
    free : tuple of str
        Dimensions left free (as :meth:`Planner.plan`).
    free_bounds : tuple of (str, float, float)
        ``(name, lower, upper)`` of the free dimensions [m].
    grasp : PlanGrasp
        The current grasp (body-frame contacts; its result is the last solve's).
    solve : WarmSolve
        The grasp's NLP solve: primal–dual solution and bounds of the next start.
    outline : tuple of ndarray
        Outline points and normals (body frame) of the clearance test.
    plan : PlanResult
        The last cold plan (the combinations and their statuses).
    """

    scenario: ObjectScenario
    dims: np.ndarray
    free: tuple
    free_bounds: tuple
    grasp: PlanGrasp
    solve: WarmSolve
    outline: tuple
    plan: PlanResult


@dataclass(frozen=True, eq=False)
class ReplanResult:
    """Outcome of :meth:`Replanner.plan` or :meth:`Replanner.replan`.

    Parameters
    ----------
    plan : PlanResult
        The plan: a cold plan's, or after a warm re-plan the kept grasp alone (its
        row ``Solve_Succeeded``, the others ``Not_Evaluated``, force bounds NaN:
        not recomputed).
    warm : bool
        The previous grasp was re-solved warm and kept.
    reason : str
        Why a re-plan fell back to a cold plan (empty when warm or when asked cold).
    warm_iterations : int
        IPOPT iterations of the warm solve (-1: none tried).
    warm_time : float
        Wall time of the warm attempt, verification included [s] (0: none tried).
    state : PlanState or None
        The start of the next re-plan (None: no grasp to start from).
    """

    plan: PlanResult
    warm: bool
    reason: str
    warm_iterations: int
    warm_time: float
    state: PlanState | None


class Replanner:
    """Algorithm 6.2 online: a cold plan, then warm re-plans of its grasp.

    Parameters
    ----------
    planner : Planner
        Its NLP and options plan cold; ``staged`` options are not supported (the
        warm solve re-optimises penetrations and slopes). A continuous-mode grasp
        is re-solved at its contacts (they do not slide); if the ordinary NLP
        does not re-converge at them after the cold plan (as on the whole-arm paper's
        ellipse with 12 samples), there is no warm start and every re-plan is
        cold.
    guard : bool
        After a warm solve, run the planner's sampling, pre-selection and force
        stage for the new scenario (:meth:`Planner.candidates`, some ms) and plan
        cold if a combination's force lower bound is now below the kept grasp's
        ``Σ|F_i|²`` — unless the last cold plan's reach search found it
        unreachable or colliding (assumed to stay so; an NLP that did not converge
        is not). Off by default: the warm re-plan then never looks beyond its
        grasp.

    Raises
    ------
    ModelError
        If the planner's options are staged.
    """

    def __init__(self, planner: Planner, guard: bool = False):
        if planner.options.staged:
            raise ModelError("Replanner: staged planning fixes the force stage's penetrations;"
                             " the warm re-plan needs them free (staged=False)")  # fmt: skip
        self.planner, self.guard = planner, bool(guard)
        self.warm = warm_solver(planner.nlp)
        self.state: PlanState | None = None
        self._request = None  # (dims, free, free_bounds) of the last cold plan
        self._arrays = None  # the warm plan's constant per-combination arrays (see _warm_plan)

    def plan(self, scenario: ObjectScenario, dims, free=(), free_bounds=None) -> ReplanResult:
        """A cold :meth:`Planner.plan`; its best grasp becomes the warm start.

        The best grasp's NLP is solved once more from its solution (the cold
        solver, which returns the multipliers the plan's solve did not keep).
        Same arguments as :meth:`Planner.plan`.
        """
        return self._cold(scenario, dims, free, free_bounds, "")

    def replan(self, scenario: ObjectScenario) -> ReplanResult:
        """Re-plan after the pose or the loads of the planned object changed.

        Parameters
        ----------
        scenario : ObjectScenario
            The same object (shape, mass, inertia, centroid) with its new pose,
            external wrench or gravity.

        Returns
        -------
        ReplanResult
            ``warm`` True when the previous grasp was kept; otherwise a cold plan
            and the ``reason``.

        Raises
        ------
        ModelError
            If nothing was planned before (call :meth:`plan` first).
        codesign.errors.RunInterrupted
            A stop was requested (:mod:`codesign._runtime.interrupt`) before or during the
            re-plan; :attr:`state` is left as it was. The warm solve has no
            iteration callback (:class:`~codesign.nlp.WarmSolver`): a request
            that arrives during it is seen right after it, a few ms later.
        """
        st = self.state
        if self._request is None:
            raise ModelError("Replanner.replan: nothing planned yet; call plan() first")
        if st is None:
            return self._cold(scenario, *self._request,
                              "no warm start: the last plan found no grasp (or its grasp did"
                              " not re-solve)")  # fmt: skip
        if not _same_object(st.scenario, scenario):
            return self._cold(scenario, *self._request,
                              "the object changed (shape, mass, inertia or centroid)")  # fmt: skip
        start = time.perf_counter()
        res = st.grasp.result
        comb = scenario.combination(st.grasp.geometry, st.outline, res.dn, res.slopes)
        solve = self.warm.resolve(comb, st.solve)
        elapsed = time.perf_counter() - start
        result = solve.result
        if not result.success:
            why = result.message or result.status
            out = self._cold(scenario, *self._request, f"the warm solve failed: {why}")
            return replace(out, warm_iterations=result.iterations, warm_time=elapsed)
        grasp = replace(st.grasp, geometry=result.point.geometry,
                        total_force=total_force(result), force_bound=math.nan,
                        result=result)  # fmt: skip
        if self.guard:
            why = self._ranking_changed(scenario, grasp)
            if why:
                out = self._cold(scenario, *self._request, why)
                return replace(out, warm_iterations=result.iterations, warm_time=elapsed)
        plan = self._warm_plan(st.plan, grasp, time.perf_counter() - start)
        self.state = replace(st, scenario=scenario, grasp=grasp, solve=solve)
        return ReplanResult(plan, True, "", result.iterations, elapsed, self.state)

    # ------------------------------------------------------------------
    def _ranking_changed(self, scenario: ObjectScenario, grasp: PlanGrasp) -> str:
        """Why another combination may now beat ``grasp`` (empty: none can)."""
        st, planner = self.state, self.planner
        c = planner.candidates(scenario, *self._request)
        failed = np.isin(st.plan.status, [STATUS_UNREACHABLE, STATUS_COLLISION])
        bound = np.where(np.isfinite(c.forces.objective), c.forces.objective, np.inf)
        below = bound < grasp.total_force * (1 - planner.options.bound_tol)
        below[failed] = False
        if grasp.combination >= 0:
            below[grasp.combination] = False
        if not np.any(below):
            return ""
        j = int(np.argmin(np.where(below, bound, np.inf)))
        return (
            f"combination {j}'s force lower bound {bound[j]:.6g} N^2 is below the kept"
            f" grasp's {grasp.total_force:.6g} N^2: the ranking may have changed"
        )

    def _cold(self, scenario, dims, free, free_bounds, reason) -> ReplanResult:
        planner = self.planner
        plan = planner.plan(scenario, dims, free, free_bounds)
        request = (frozen(np.asarray(dims, dtype=float)), tuple(free),
                   None if free_bounds is None else dict(free_bounds))  # fmt: skip
        self.state, self._request = None, request
        if plan.success:
            best = plan.best
            res = best.result
            lo, hi = planner.bounds(dims, free, free_bounds)
            outline = scenario.outline(planner.problem.outline_samples)
            comb = scenario.combination(best.geometry, outline, res.dn, res.slopes)
            solve = self.warm.solve(comb, lo, hi, dims0=res.dims, q_g0=res.q_g, gains0=res.gains)
            if solve.result.success:
                index = planner.model.topology.dimension_index
                bounds = tuple((n, float(lo[index(n)]), float(hi[index(n)])) for n in free)
                self.state = PlanState(scenario, request[0], request[1], bounds, best, solve,
                                       outline, plan)  # fmt: skip
        return ReplanResult(plan, False, reason, -1, 0.0, self.state)

    def _warm_plan(self, last: PlanResult, grasp: PlanGrasp, elapsed: float) -> PlanResult:
        """The kept grasp as a :class:`PlanResult` over the last cold plan's combinations.

        The per-combination arrays depend only on the last cold plan, the kept
        combination and its status: built once and shared (they are read-only).
        """
        key = (grasp.combination, grasp.result.status)
        if self._arrays is None or self._arrays[0] != key or self._arrays[1] is not last:
            m = len(last.combinations)
            status = np.full(m, STATUS_SKIPPED, dtype=object)
            message = np.full(m, "not re-evaluated (warm re-plan of the previous grasp)",
                              dtype=object)  # fmt: skip
            if grasp.combination >= 0:
                status[grasp.combination] = grasp.result.status
                message[grasp.combination] = ""
            self._arrays = (key, last, frozen(status, str), frozen(message, str),
                            frozen(np.full(m, np.nan)))  # fmt: skip
        _key, _last, status, message, nan = self._arrays
        forces_found = np.full(len(last.combinations), np.nan)
        if grasp.combination >= 0:
            forces_found[grasp.combination] = grasp.total_force
        nlp_time = grasp.result.solve_time
        return PlanResult(
            success=True, reason="", best=grasp, ranking=(grasp,),
            combinations=last.combinations, status=status, message=message, force_bound=nan,
            total_force=frozen(forces_found), n_solves=1, n_reach=0, mode=last.mode,
            timings=PlanTimings(0.0, 0.0, 0.0, 0.0, nlp_time, 0.0, elapsed),
        )  # fmt: skip


def _same_object(a: ObjectScenario, b: ObjectScenario) -> bool:
    """Same shape (the same object or equal), mass, inertia and centroid."""
    same_shape = a.shape is b.shape
    if not same_shape:
        try:
            same_shape = bool(a.shape == b.shape)
        except ValueError:  # array fields compared elementwise
            same_shape = False
    return (same_shape and a.mass == b.mass and a.inertia == b.inertia
            and np.array_equal(a.centroid, b.centroid))  # fmt: skip
