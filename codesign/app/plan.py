"""Algorithm 6.2 for a study's gripper: what ``codesign plan`` does.

Import convention::

    import codesign as cds
    ok, text = cds.app.plan.plan_study(cds.study.load("studies/plan_parallel_jaw.toml"))
"""

from __future__ import annotations

import numpy as np

from codesign.app.compose import plan_options, synthesis_spec
from codesign.planning import Planner
from codesign.synthesis import solvers_for

__all__ = ["plan_study"]


def plan_study(study) -> tuple[bool, str]:
    """Algorithm 6.2 for the study's gripper (its fixed dimensions) and first object.

    Dimensions with ``lower < upper`` in the study stay free (e.g. the gripper's
    base, placed by the robot); the others are the given gripper.
    """
    spec = synthesis_spec(study)
    solvers = solvers_for(spec)
    dims = [d.nominal if d.fixed else 0.5 * (d.lower + d.upper) for d in study.gripper.dimensions]
    free = tuple(study.gripper.free_dimensions)
    bounds = {d.name: (d.lower, d.upper) for d in study.gripper.dimensions if not d.fixed}
    planner = Planner(solvers.nlp, plan_options(study))
    lines = []
    ok_all = True
    for scen in spec.scenarios:
        plan = planner.plan(scen, np.asarray(dims, dtype=float), free, bounds)
        ok_all &= bool(plan.success)
        if not plan.success:
            lines.append(f"{scen.name}: no stable grasp: {plan.reason}")
            continue
        best = plan.best
        res = best.result
        where = np.round(best.s, 4).tolist()
        lines.append(f"{scen.name}: best grasp at boundary fractions {where},"
                     f" total force {best.total_force:.4g} N^2, margin {res.margin:.4g},"
                     f" decay rate {res.decay_rate:.4g} 1/s; {plan.n_solves} NLP solves,"
                     f" {len(plan.ranking)} stable grasps ranked")  # fmt: skip
        lines.append(
            f"  gains {np.round(res.gains, 4).tolist()}, q_g {np.round(res.q_g, 4).tolist()}"
        )
    return ok_all, "\n".join(lines)
