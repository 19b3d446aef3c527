"""Algorithm 6.2 — grasp planning for a given gripper, and its grasp-region maps (Bloss, 1993).

docs/theory/codesign.rst (the whole-arm paper §6, Riedel et al., 2010). The gripper's dimensions
are given (the caller may leave some free, e.g. the base position). For each k-combination of
boundary samples: the force distribution (``min Σ|F_i|²``), the reachability of
the pad placements and stabilising gains by the co-design NLP with fixed
dimensions (lower = upper bounds); the stable grasp with the least total force
``Σ|F_i|²`` is selected and the others are ranked.

Search options (Riedel et al., 2010):

- ``preselect``: cheap necessary tests before the force stage — the pad-pair
  distances a combination needs must lie within the gripper's range (sampled over
  the joints and free dimensions, widened by the sampling error and the
  penetration range), each pad on its own must reach the centre its contact
  needs (its sampled reachable set, widened the same way; with every dimension
  fixed this rejects what the reach search would find unreachable, in a
  fraction of its time), and the load must be balanceable inside the friction
  cones (:func:`codesign.forces.preselect`'s test; it is the force stage's own
  first certificate, so it is read from the force stage, which proves it by LP
  only for the rows its QP cannot solve: ``Preselect_Rejected`` rows are the
  same, without an LP for every row);
- ``first_feasible``: evaluate in ascending force-stage order and stop at the
  first grasp that meets every limit (verified by :func:`codesign.nlp.verify`
  inside :meth:`CodesignNLP.solve`);
- ``screen``: each NLP start's geometry NLP first (the co-design NLP without its
  stability constraints, a relaxation); a start it finds locally infeasible is
  recorded ``Screen_Infeasible`` without the full solve (off by default: it pays
  where many combinations that reach the NLP are geometrically infeasible, as
  for a whole-arm gripper);
- ``mode="continuous"``: the contact positions become continuous NLP variables
  along the boundary (:class:`~codesign.nlp.ContactSearchNLP`). Multi-start:
  each of the ``multistart`` best discrete grasps starts one search, in which
  every contact slides along a stretch of ``±window`` sample spacings of the
  boundary (a C² quintic Hermite curve through knots of the shape's exact points,
  tangents and curvatures; corners and concave boundary end a stretch), warm-
  started from the discrete solution. A contact that stops at a stretch's end
  re-centres it and the NLP is solved again; a failed solve is retried on a
  stretch half as long (``rounds`` solves at most). Every continuous grasp is
  verified with the shape's *exact* geometry at its positions (the ordinary NLP
  polishes it there if the curve's interpolation error makes that fail). The
  continuous optimum is local to the starts; the discrete search's bound-based
  exactness does not extend to it.

Exactness of the search: the force stage uses exactly the NLP's friction cone and
force bounds, so it is a relaxation of the NLP and its ``Σ|F|²`` is a lower bound
of the NLP's. Combinations are solved in ascending order of that bound and the
search stops when the bound reaches the best verified grasp: the result is the
one exhaustive evaluation of every combination by the same NLP would select (up
to ``bound_tol`` and to the NLP finding each combination's optimum from its
starts). By default (``staged=False``) the NLP re-optimises penetrations and
slopes; ``staged=True`` fixes them at the force stage's least-force distribution
(the whole-arm paper's algorithm literally; it misses grasps whose least-force
distribution cannot be stabilised, and on the whole-arm benchmark it needs more
solves, not fewer).

Before the NLP, a batched reach search (:class:`ReachSolver`) places the pads
on the contacts; a combination it cannot reach is ``Unreachable``, and when the
placements are isolated (free joints and dimensions ≤ 2k) and all of them put a
link inside the object it is a ``Collision`` — neither costs an NLP solve.

Warm re-planning (the online loop): :class:`Replanner` plans cold once, then
:meth:`Replanner.replan` answers a small change of the object's pose or loads
(what the planner sees between control cycles) by re-solving the previous best
grasp's combination first, its NLP started from the previous primal–dual
solution (:class:`~codesign.nlp.WarmSolver`: IPOPT's warm start, the pose and
loads being NLP parameters, nothing rebuilt, no reach search). It keeps the
grasp when that solve converges and verifies, and falls back to a full cold
plan when it does not (or the object changed). The re-plan is local: it is the
cold plan's answer while the change does not reorder the ranking; with
``guard=True`` it recomputes the force stage and plans cold when another
combination's lower bound drops below the kept grasp's force (unless the last
plan found it unreachable or colliding). On the whole-arm paper's grasp at
N = 36, a 0.1 mm step is re-planned in 5 IPOPT iterations (cold: one NLP of 60
and 12 more solves). After a 1 mm or 0.1 N step the cold plan picks another
combination, 1–4 N² lighter: one whose NLP stopped at ``max_iter`` (100) in
the first plan and converges at the moved pose. The warm re-plan keeps the
first plan's grasp; the guard re-checks such combinations and so plans cold
(``python -m benchmarks planning``).

A gripper whose pads sit on independent chains (one pad per chain, no free
dimension shared by two chains: ``three_finger``, a fixed ``parallel_jaw`` or
``two_finger_2r``) is placed chain by chain (:class:`ChainReach`): a table of
reach verdicts over (sample, pad) screens every combination at once, vectorised
(:func:`reach_screen`), before the force stage when pre-selecting (the reach
table is then part of the pre-selection) and after it otherwise.
:func:`exhaustive_plan` is Riedel et al.'s (2010) case E: every combination through the
force stage, the reach screen and the NLP, none pruned — the reference the
pruned search must reproduce. On an executor (:mod:`codesign.parallel`) its
force stage and NLPs run on the workers, each NLP from the reach placements
this process found, so the verdicts are the in-process ones. Near-ties of the
best ``Σ|F|²`` (within ``bound_tol``) go to the combination first in ascending
force-bound order in both searches, so they select the same grasp.

The steps it shares with Algorithm 6.1 live in :mod:`codesign.scenario`
(:class:`~codesign.scenario.ObjectScenario`, the combinations, the force stage
and the batched reach search :class:`~codesign.scenario.ReachSolver`).

:func:`grasp_region_map` runs the same steps for *every* ordered pair of
boundary samples of a two-pad gripper, without pruning, and returns the feasible
regions over the two contact positions (:class:`GraspRegionMap`).

Import convention::

    import codesign as cds
    nlp = cds.nlp.build_nlp(problem, options)             # once
    planner = cds.planning.Planner(nlp, cds.planning.PlanOptions(samples=36))
    plan = planner.plan(scenario, dims, free=("base_x", "base_y"))
    replanner = cds.planning.Replanner(planner)           # online: cold once, then warm
    first = replanner.plan(scenario, dims, free=("base_x", "base_y"))
    moved = replanner.replan(dataclasses.replace(scenario, pose=new_pose))
"""

from __future__ import annotations

from codesign.planning._chains import ChainReach, ReachScreen, chain_reach, reach_screen
from codesign.planning._exhaustive import exhaustive_plan
from codesign.planning._planner import (
    PLAN_MODES,
    Candidates,
    Evaluation,
    PlanGrasp,
    Planner,
    PlanOptions,
    PlanResult,
    PlanTimings,
    plan_grasp,
)
from codesign.planning._regions import GraspRegionMap, RegionTimings, grasp_region_map
from codesign.planning._replan import PlanState, Replanner, ReplanResult

__all__ = [
    "PLAN_MODES",
    "Candidates",
    "ChainReach",
    "Evaluation",
    "GraspRegionMap",
    "PlanGrasp",
    "PlanOptions",
    "PlanResult",
    "PlanState",
    "PlanTimings",
    "Planner",
    "ReachScreen",
    "RegionTimings",
    "ReplanResult",
    "Replanner",
    "chain_reach",
    "exhaustive_plan",
    "grasp_region_map",
    "plan_grasp",
    "reach_screen",
]
