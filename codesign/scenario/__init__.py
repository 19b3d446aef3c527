"""The per-grasp steps Algorithms 6.1 and 6.2 share: scenarios, combinations, force stage, reach.

Both :mod:`codesign.synthesis` (Algorithm 6.1) and :mod:`codesign.planning`
(Algorithm 6.2) turn an object into grasp candidates the same way, and this
package is that one way:

- :class:`ObjectScenario`: one object to grasp (shape, pose, mass properties,
  loads) and :func:`body_boundary`, its boundary samples in the body frame;
- :func:`enumerate_combinations` → :class:`CombinationSet`: the k-combinations
  of contact candidates (ordered; optionally pre-selected, Riedel et al., 2010);
- :func:`force_stage` → :class:`ForceStage`: the least ``Σ|F_i|²`` force
  distribution of each combination inside the co-design NLP's own friction cone
  (:meth:`codesign.nlp.GraspProblem.friction_cone`) and force bounds, a
  relaxation of the NLP; :func:`pad_radii`, :func:`penetration_bounds`;
- :class:`ReachSolver` (:func:`reach_solver`): batched projected
  Levenberg–Marquardt placements of the pads on the contacts over a grid of
  joint starts, with :class:`ReachTask`, :class:`Placements`,
  :func:`world_contacts` and :func:`total_force`.

Statuses a candidate can end with before any NLP solve: :data:`STATUS_PRESELECT`,
:data:`STATUS_FORCE`, :data:`STATUS_UNREACHABLE`, :data:`STATUS_COLLISION`; and
those of the planner's search, :data:`STATUS_PRUNED`, :data:`STATUS_SKIPPED`.

Import convention::

    import codesign as cds
    combos = cds.scenario.enumerate_combinations(boundary, k=2)
    stage = cds.scenario.force_stage(problem, scenario, combos)
"""

from __future__ import annotations

from codesign.scenario._reach import (
    Placements,
    ReachSolver,
    ReachTask,
    reach_solver,
    total_force,
    world_contacts,
)
from codesign.scenario._scenario import (
    STATUS_COLLISION,
    STATUS_FORCE,
    STATUS_PRESELECT,
    STATUS_PRUNED,
    STATUS_SKIPPED,
    STATUS_UNREACHABLE,
    CombinationSet,
    ForceStage,
    ObjectScenario,
    body_boundary,
    enumerate_combinations,
    force_stage,
    pad_radii,
    penetration_bounds,
)

__all__ = [
    "STATUS_COLLISION",
    "STATUS_FORCE",
    "STATUS_PRESELECT",
    "STATUS_PRUNED",
    "STATUS_SKIPPED",
    "STATUS_UNREACHABLE",
    "CombinationSet",
    "ForceStage",
    "ObjectScenario",
    "Placements",
    "ReachSolver",
    "ReachTask",
    "body_boundary",
    "enumerate_combinations",
    "force_stage",
    "pad_radii",
    "penetration_bounds",
    "reach_solver",
    "total_force",
    "world_contacts",
]
