"""Algorithm 6.2 for a study's gripper: what ``codesign plan`` does.

For each object of the study, the least-force stable grasp of the study's given
gripper (its fixed dimensions; dimensions with ``lower < upper`` stay free, e.g.
the base placed by the robot) is planned, simulated nonlinearly and written to a
results file like ``codesign run``'s: ``/object/<name>``, the best grasp as
``/designs/<name>`` (with its linearisation, contacts and simulation),
``/plan/<name>`` (every combination's status, force bound and verified force),
the ``[maps]`` sections through each grasp, ``/timings``; so ``show``, ``plot``,
``map`` and ``simulate`` work on it.

Import convention::

    import codesign as cds
    outcome = cds.app.plan.plan_study(cds.study.load("studies/plan_parallel_jaw.toml"))
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from codesign import results as results_io
from codesign._runtime.signals import stopping
from codesign._util import counted
from codesign.app.compose import plan_options, synthesis_spec
from codesign.app.maps import MAP_SUFFIX, section_through
from codesign.app.stored import topology_record
from codesign.errors import StudyError
from codesign.planning import Planner
from codesign.scenario import body_boundary
from codesign.stability import Simulator
from codesign.synthesis import design_record, solvers_for

__all__ = ["PlanOutcome", "plan_study"]


@dataclass(frozen=True)
class PlanOutcome:
    """What ``plan`` produced.

    Attributes
    ----------
    path : Path
        The results file.
    success : bool
        Every object has a stable grasp.
    text : str
        One paragraph per object (what ``codesign plan`` prints).
    designs : tuple of str
        The design ids of the best grasps stored (``design0``, ``design1``, … in object
        order, as `codesign run` names its designs; each design's ``scenario`` names its
        object).
    wall_time : float
        Seconds [s].
    """

    path: Path
    success: bool
    text: str
    designs: tuple
    wall_time: float


def plan_study(study, *, output: Path | None = None) -> PlanOutcome:
    """Plan every object's grasp for the study's gripper and write a results file.

    Parameters
    ----------
    study : codesign.study.Study
    output : Path, optional
        Results file; default the study's ``[output] path``.

    Raises
    ------
    StudyError
        If the results file exists.
    codesign.errors.RunInterrupted
        SIGINT or SIGTERM stopped it (:mod:`codesign._runtime.signals`): before the file
        was created, or between objects, plans and maps (the file's status is
        then ``interrupted``).
    """
    path = Path(output if output is not None else study.output.path)
    untouched = f"{path} is unchanged" if path.exists() else "nothing was written"
    with stopping("plan", untouched) as stop:
        stop.check()  # a signal since the command line started: nothing is touched
        return _plan(study, path, stop)


def _plan(study, path: Path, stop) -> PlanOutcome:
    start = time.perf_counter()
    if path.exists():
        raise StudyError(f"{path}: results file exists; remove it to plan again")
    spec = synthesis_spec(study)
    solvers = solvers_for(spec)
    model = solvers.model
    dims = [d.nominal if d.fixed else 0.5 * (d.lower + d.upper) for d in study.gripper.dimensions]
    free = tuple(study.gripper.free_dimensions)
    bounds = {d.name: (d.lower, d.upper) for d in study.gripper.dimensions if not d.fixed}
    options = plan_options(study)
    planner = Planner(solvers.nlp, options)
    simulator = Simulator(model)
    lines, designs, ok_all = [], [], True
    path.parent.mkdir(parents=True, exist_ok=True)
    stop.check()
    with results_io.ResultsWriter(path, study.source_text, study.name,
                                  topology=topology_record(study)) as writer:  # fmt: skip
        stop.hint = f"{path} is incomplete (status interrupted): remove it to plan again"
        for scen in spec.scenarios:
            stop.check()  # the safe points: between objects, plans and maps
            writer.write_object(scen.name, body_boundary(scen, options.samples), mass=scen.mass,
                                inertia=scen.inertia, pose=scen.pose, centroid=scen.centroid,
                                wrench=scen.wrench, gravity=scen.gravity)  # fmt: skip
            plan = planner.plan(scen, np.asarray(dims, dtype=float), free, bounds)
            stop.check()  # a plan a stop request cut short is not stored
            ok_all &= bool(plan.success)
            design = ""
            if plan.success:
                res = plan.best.result
                try:
                    sim = simulator.run(res.point)
                except (RuntimeError, ValueError):  # recorded as no simulation, not fatal
                    sim = None
                design = f"design{len(designs)}"  # the ids `codesign run` uses too
                writer.write_design(design, res, model, sim, scenario=scen.name,
                                    combination=plan.best.combination,
                                    record=design_record(res, model))  # fmt: skip
                designs.append(design)
                for axes, frame in itertools.product(study.maps.sections, study.maps.frames):
                    stop.check()
                    gmap = section_through(model, res.point, study, axes, frame=frame,
                                           resolution=study.maps.resolution,
                                           span=study.maps.span)  # fmt: skip
                    writer.write_map(f"{design}_{axes[0]}_{axes[1]}{MAP_SUFFIX[frame]}", gmap,
                                     design=design)  # fmt: skip
            writer.write_plan(scen.name, plan, design)
            lines.append(_paragraph(scen.name, plan, model))
        writer.write_timings(total=time.perf_counter() - start)
        writer.complete()
    return PlanOutcome(path, ok_all, "\n".join(lines), tuple(designs),
                       time.perf_counter() - start)  # fmt: skip


def _paragraph(name: str, plan, model) -> str:
    """One object's plan in words, with names and units."""
    if not plan.success:
        return f"{name}: no stable grasp: {plan.reason}"
    best, res = plan.best, plan.best.result
    from codesign.maps import gain_units

    where = ", ".join(f"{s:.4f}" for s in best.s)
    gains = ", ".join(
        f"{n} = {v:.4g} {u}"
        for n, v, u in zip(model.controller.gain_names, res.gains, gain_units(model), strict=True)
    )
    joints = ", ".join(
        f"{j.name or f'joint {i}'} = {v:.4g} {'rad' if j.kind == 'revolute' else 'm'}"
        for i, (j, v) in enumerate(zip(model.topology.joints, res.q_g, strict=True))
    )
    return (
        f"{name}: best grasp at boundary fractions s = ({where}), Σ|F|² = "
        f"{best.total_force:.4g} N², criterion margin {res.margin:.4g}, decay rate "
        f"{res.decay_rate:.4g} 1/s; {counted(plan.n_solves, 'NLP solve')}, "
        f"{counted(len(plan.ranking), 'stable grasp')} ranked\n  gains: {gains}\n"
        f"  joints: {joints}"
    )
