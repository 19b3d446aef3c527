"""
Planning and re-planning a grasp
================================

Algorithm 6.2 for a given whole-arm finger: plan a grasp of the ellipse cold,
then follow it while a sideways push on the object grows by 0.5 N per step. Each
re-plan restarts the previous grasp's NLP from its own solution (pose and loads are
parameters of the NLP, nothing is rebuilt); the IPOPT iterations of each are printed
below. A failed warm solve would fall back to a full plan. See :doc:`/guide/planning`.
"""

import dataclasses

import matplotlib.pyplot as plt
import numpy as np

import gripper_topologies
from codesign.contact import rubber_like
from codesign.model import GraspModel
from codesign.nlp import GraspProblem, NLPOptions, build_nlp
from codesign.objects import Ellipse
from codesign.planning import Planner, PlanOptions, Replanner
from codesign.plots import plot_grasp
from codesign.scenario import ObjectScenario

model = GraspModel(gripper_topologies.load("whole_arm_2r"), rubber_like(), "scalar")
problem = GraspProblem(model, f_min=1.0, f_max=50.0, gain_lower=[0, -1e4, 0, -100],
                       gain_upper=[1e4, 1e4, 100, 100], friction_margin=0.8,
                       clearance=0.01)  # fmt: skip
nlp = build_nlp(problem, NLPOptions(stability="criterion"))
shape = Ellipse(0.12, 0.08)  # [m]
scenario = ObjectScenario.from_shape("ellipse", shape, [0.02, 0.17, 0.0], density=950.0,
                                     thickness=0.06, gravity=(0.0, -9.81))  # fmt: skip
replanner = Replanner(Planner(nlp, PlanOptions(samples=12)))  # 12 boundary samples
dims = model.topology.dimension_nominal  # the finger as built; its base may move
first = replanner.plan(scenario, dims, free=("base_x", "base_y"))
print(f"cold plan: {first.plan.reason or 'success'}, {first.plan.n_solves} NLP solves, "
      f"total force {first.plan.best.total_force:.2f} N^2")  # fmt: skip

steps, iterations, forces = [], [], []
for step in range(1, 9):
    push = (0.5 * step, 0.0, 0.0)  # force [N] along +x and moment [N*m] on the object
    out = replanner.replan(dataclasses.replace(scenario, wrench=np.array(push)))
    steps.append(step)
    iterations.append(out.warm_iterations if out.warm else np.nan)
    forces.append(out.plan.best.total_force)
    print(f"step {step}: warm {out.warm}, {out.warm_iterations} iterations, "
          f"total force {out.plan.best.total_force:.3f} N^2")  # fmt: skip

fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(9, 3.6), layout="constrained")
ax1.bar(steps, iterations, color="C0")
ax1.set_xlabel("re-plan step (+0.5 N each)")
ax1.set_ylabel("IPOPT iterations of the warm solve")
ax2.plot(steps, forces, "o-", color="C1")
ax2.set_xlabel("re-plan step (+0.5 N each)")
ax2.set_ylabel("total squeeze Σ|F|² [N²]")
fig.suptitle("warm re-planning under a growing sideways push")

# %%
# The last grasp, to scale.
fig = plot_grasp(model, out.plan.best.result.point, shape)
