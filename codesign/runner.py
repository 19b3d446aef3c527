"""The study runner: a study file in, a self-describing HDF5 results file out.

This is what ``codesign run`` does (DESIGN.md "Study files", "Results", "Scale"):

1. map the validated :class:`~codesign.study.Study` onto a
   :class:`~codesign.synthesis.SynthesisSpec` (:func:`synthesis_spec`);
2. run Algorithm 6.1 (:func:`codesign.synthesis.run_synthesis`) with its work
   units on an executor of :mod:`codesign.parallel` (local processes or Dask),
   writing every finished unit to the results file at once, so a killed run loses
   at most the units in flight; ``resume=True`` reads the finished units back from
   the file and runs only the rest, which ends with the same results as an
   uninterrupted run (units are deterministic and stored in canonical order);
3. store the refined designs (with their nonlinear simulation), the study's
   gain-space maps through each design, and the timings, then mark the file
   complete — only then.

Import convention::

    import codesign as cds
    outcome = cds.runner.run_study(cds.study.load("studies/whole_arm_ellipse.toml"))
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import partial
from pathlib import Path

import numpy as np

from codesign import results as results_io
from codesign.errors import StudyError
from codesign.maps import gain_section
from codesign.nlp import CodesignResult, NLPOptions, verify
from codesign.parallel import make_executor
from codesign.planning import ObjectScenario
from codesign.simulate import Simulator
from codesign.synthesis import (
    CellRecord,
    SynthesisSpec,
    prepare,
    run_synthesis,
    run_unit,
    solvers_for,
)

__all__ = ["RunOutcome", "gain_bounds", "run_study", "synthesis_spec"]


@dataclass(frozen=True)
class RunOutcome:
    """What a study run produced.

    Attributes
    ----------
    path : Path
        The results file.
    success : bool
        A feasible design was found and verified.
    message : str
        Why not, when it was not.
    designs : tuple of str
        Ids of the designs stored.
    n_units : int
        Work units of the run; ``n_resumed`` of them were read back from the file.
    n_resumed : int
    wall_time : float
        Seconds [s].
    """

    path: Path
    success: bool
    message: str
    designs: tuple
    n_units: int
    n_resumed: int
    wall_time: float


def gain_bounds(control, controller_names) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper gain bounds of a study's ``[control]`` table, per gain name.

    Symmetric stiffness gains (``kps``, ``kp_j``, ``kp_s_ij``) get
    ``[kp_min, kp_max]``, damping ones ``[kd_min, kd_max]``; anti-symmetric gains
    (``kpas``, ``kp_as_ij`` …) ``[−kpas_max, kpas_max]`` and ``[−kdas_max, kdas_max]``.
    Off-diagonal symmetric entries of the ``full`` structure get ``±kp_max``/``±kd_max``.
    """
    lower, upper = [], []
    for name in controller_names:
        stiff = name.startswith("kp")
        if "as" in name.split("_")[0] or "_as_" in name:
            bound = control.kpas_max if stiff else control.kdas_max
            lower.append(-bound)
            upper.append(bound)
            continue
        off_diagonal = name.count("_") == 2 and name[-2] != name[-1]
        hi = control.kp_max if stiff else control.kd_max
        lo = control.kp_min if stiff else control.kd_min
        lower.append(-hi if off_diagonal else lo)
        upper.append(hi)
    return np.array(lower, dtype=float), np.array(upper, dtype=float)


def _scenarios(study) -> tuple[ObjectScenario, ...]:
    loads = study.loads
    wrench = np.array([loads.force[0], loads.force[1], loads.moment], dtype=float)
    out = []
    for obj in study.objects:
        props = obj.mass_properties()
        out.append(ObjectScenario(obj.name, obj.build_shape(), np.asarray(obj.pose, dtype=float),
                                  props.mass, props.inertia, props.centroid, wrench,
                                  np.asarray(loads.gravity_vector, dtype=float)))  # fmt: skip
    return tuple(out)


def synthesis_spec(study) -> SynthesisSpec:
    """The :class:`~codesign.synthesis.SynthesisSpec` of a validated study."""
    from codesign.model import Controller

    topology = study.topology
    control, contact, search = study.control, study.contact, study.search
    names = Controller(control.structure, topology.n_joints).gain_names
    lower, upper = gain_bounds(control, names)
    ipopt = tuple(
        (key.removeprefix("ipopt."), value)
        for key, value in study.solver.nlpsol_options().items()
        if key.startswith("ipopt.")
    )
    omega0 = control.omega0 if control.omega0 is not None else 900.0
    options = NLPOptions(
        stability=control.stability,
        margin_min=max(control.margin_min, 1e-6),
        sigma_min=control.sigma_min,
        omega0=omega0,
        ipopt=ipopt,
    )
    dims = study.gripper.dimensions
    return SynthesisSpec(
        topology=topology,
        contact_law=contact.build_law(),
        scenarios=_scenarios(study),
        f_min=contact.f_min,
        f_max=contact.f_max,
        gain_lower=tuple(lower),
        gain_upper=tuple(upper),
        controller=control.structure,
        friction_margin=contact.friction_margin,
        torque_limits=tuple(study.gripper.torque_limits) if study.gripper.torque_limits else None,
        clearance=study.gripper.clearance,
        options=options,
        dims_lower=tuple(d.lower for d in dims),
        dims_upper=tuple(d.upper for d in dims),
        cells=tuple(d.cells for d in dims),
        samples=search.samples,
        preselect=search.preselect,
        chunk_size=study.output.chunk_size,
        simulate=False,  # the runner simulates each stored design itself (full trajectory)
    )


def _call_unit(spec, _state, unit):
    """Executor entry point: the worker's cached solvers come from ``solvers_for``."""
    return run_unit(spec, unit)


def _stored_records(writer, unit) -> list[CellRecord] | None:
    """The records of a unit already in the file, or None if any is missing."""
    table = writer.stored_rows(unit.scenario, unit.combination_ids)
    if table is None:
        return None
    return [CellRecord(**row) for row in table]


def _design_result(problem, options, point, status="Refined", message="") -> CodesignResult:
    """A :class:`~codesign.nlp.CodesignResult` re-verified from the model at ``point``."""
    ok, why, lin, crit, contacts, tau, residual = verify(problem, options, point)
    return CodesignResult(
        success=ok, status=status, message=why or message, iterations=0, solve_time=0.0,
        objective=float(np.sum(contacts.f_n**2 + contacts.f_t**2)), dims=point.dims,
        q_g=point.q[3:], gains=point.gains, dn=contacts.dn, slopes=point.slopes,
        f_n=contacts.f_n, f_t=contacts.f_t, forces=contacts.forces, tau_star=tau,
        alpha=float(crit.alpha), beta=float(crit.beta), gamma=float(crit.gamma),
        delta=float(crit.delta), margin=float(crit.margin), certified=bool(crit.certified),
        decay_rate=lin.decay_rate, residual=residual, point=replace(point, tau_star=tau),
    )  # fmt: skip


def run_study(
    study,
    *,
    workers: int | None = None,
    scheduler=None,
    resume: bool = False,
    progress: Callable[[int, int], None] | None = None,
    output: Path | None = None,
) -> RunOutcome:
    """Run a study and write its results file.

    Parameters
    ----------
    study : codesign.study.Study
    workers : int, optional
        Local worker processes (default: all cores; 1 = in this process).
    scheduler : str, optional
        Address of a Dask scheduler (``tcp://host:port``) instead of local processes.
    resume : bool
        Continue a killed run from its results file (a complete file is left as is).
    progress : callable, optional
        ``progress(done, total)`` in (combination, cell) pairs.
    output : Path, optional
        Results file; default the study's ``[output] path``.

    Raises
    ------
    StudyError
        If the results file exists and ``resume`` is not set.
    """
    start = time.perf_counter()
    path = Path(output if output is not None else study.output.path)
    if path.exists() and not resume:
        raise StudyError(f"{path}: results file exists; use --resume to continue it "
                         "or remove it to start again")  # fmt: skip
    if resume and path.exists():
        with results_io.open(path, warn=False) as done_file:
            if done_file.complete:
                designs = tuple(done_file.designs)
                return RunOutcome(path, bool(designs), "already complete", designs, 0, 0, 0.0)
        writer = results_io.ResultsWriter.resume(path)
    else:
        path.parent.mkdir(parents=True, exist_ok=True)
        writer = results_io.ResultsWriter(path, study.source_text, study.name)
    spec = synthesis_spec(study)
    counts = {"units": 0, "resumed": 0}

    with writer, make_executor(workers, scheduler) as executor:
        _declare(writer, spec)

        def execute(_function, units):
            units = list(units)
            out: list = [None] * len(units)
            pending = []
            for i, unit in enumerate(units):
                stored = _stored_records(writer, unit)
                if stored is None:
                    pending.append(i)
                else:
                    out[i] = stored
            counts["units"], counts["resumed"] = len(units), len(units) - len(pending)
            # progress in (combination, cell) pairs, live as units finish
            total = sum(len(u.combination_ids) for u in units) * spec.n_cells
            done = [sum(len(r) for r in out if r is not None)]
            if progress is not None:
                progress(done[0], total)

            def finished(j, records):
                writer.append_feasibility(records)
                out[pending[j]] = records
                done[0] += len(records)
                if progress is not None:
                    progress(done[0], total)

            executor.map_units(partial(_call_unit, spec), [units[i] for i in pending],
                               on_result=finished)  # fmt: skip
            return out

        result = run_synthesis(spec, progress=progress, executor=execute)
        _write_rejected(writer, result)
        designs = _write_designs(writer, spec, study, result)
        writer.write_timings(
            build=result.timings.build, force_stage=result.timings.force_stage,
            nlp=result.timings.nlp, refine=result.timings.refine,
            total=time.perf_counter() - start,
        )  # fmt: skip
        writer.complete()
    return RunOutcome(path, bool(result.success and designs), result.message, designs,
                      counts["units"], counts["resumed"], time.perf_counter() - start)  # fmt: skip


def _declare(writer, spec) -> None:
    """Write the objects and their combinations, then allocate the feasibility tables.

    The tables must exist before the first unit is stored; the preparation is
    deterministic and cheap (:func:`codesign.synthesis.prepare`).
    """
    model = solvers_for(spec).model
    for scen, (name, boundary, _outline, combos, stage) in zip(spec.scenarios, prepare(spec),
                                                                strict=True):  # fmt: skip
        writer.write_object(name, boundary, mass=scen.mass, inertia=scen.inertia,
                            pose=scen.pose, centroid=scen.centroid, wrench=scen.wrench,
                            gravity=scen.gravity)  # fmt: skip
        writer.write_combinations(name, combos, stage)
    lower, upper = spec.cell_bounds()
    writer.start_feasibility(model, lower, upper, spec.cells)


def _write_rejected(writer, result) -> None:
    """Store the combinations rejected before the NLP (pre-selection, force stage)."""
    from codesign.results import FeasibilityRow

    for s, st in enumerate(result.studies):
        done = writer.done(s)
        rows = [
            FeasibilityRow(
                scenario=s,
                combination=int(j),
                cell=int(c),
                success=False,
                status=str(st.status[j, c]),
                message=str(st.message[j, c]),
            )
            for j, c in zip(*np.nonzero(~done), strict=True)
        ]
        if rows:
            writer.append_feasibility(rows)


def _write_designs(writer, spec, study, result) -> tuple[str, ...]:
    """Store the refined design per scenario, its simulation and its gain maps."""
    refined = result.refined
    if refined is None or not refined.scenarios:
        return ()
    solvers = solvers_for(spec)
    model, problem = solvers.model, solvers.problem
    simulator = Simulator(model)
    ids = []
    for n, case in enumerate(refined.scenarios):
        if case.point is None:
            continue
        design = _design_result(problem, spec.options, case.point, message=case.message)
        try:
            sim = simulator.run(design.point) if design.success else None
        except (RuntimeError, ValueError) as exc:  # recorded, not fatal
            sim = None
            design = replace(design, message=f"{design.message} simulation failed: {exc}")
        design_id = f"design{n}"
        writer.write_design(design_id, design, model, sim, scenario=case.scenario,
                            combination=case.combination, cell=refined.cell)  # fmt: skip
        ids.append(design_id)
        for axes in study.maps.sections or ():
            if design.success and all(a in model.controller.gain_names for a in axes):
                gmap = gain_section(
                    model, design.point, axes=tuple(axes),
                    resolution=study.maps.resolution, span=study.maps.span,
                )  # fmt: skip
                writer.write_map(f"{design_id}_{axes[0]}_{axes[1]}", gmap, design=design_id)
    return tuple(ids)


# ---------------------------------------------------------------------------
# show, plan, simulate: the library side of the other CLI verbs
# ---------------------------------------------------------------------------


def summary(path) -> str:
    """A text summary of a results file: study, status, counts, best designs, timings."""
    lines = []
    with results_io.open(path, warn=False) as f:
        lines.append(f"{path}: study {f.study_name!r}, status {f.status}, codesign {f.version}")
        feas = f.feasibility
        for name in f.objects:
            if feas is None:
                break
            table = feas[name]
            n_ok = int(np.count_nonzero(table.feasible))
            m, n_cells = table.feasible.shape
            per_cell = np.count_nonzero(table.feasible, axis=0)
            lines.append(f"  object {name!r}: {m} combinations x {n_cells} cells, {n_ok} feasible;"
                         f" feasible per cell {per_cell.tolist()}")  # fmt: skip
            statuses, counts = np.unique(np.asarray(table.status, dtype=str), return_counts=True)
            top = sorted(zip(counts.tolist(), statuses.tolist(), strict=True), reverse=True)[:4]
            lines.append("    statuses: " + ", ".join(f"{s} x {c}" for c, s in top))
        for design_id, d in f.designs.items():
            lines.append(f"  {design_id}: margin {d.margin:.4g}, certified {bool(d.certified)},"
                         f" decay rate {d.decay_rate:.4g} 1/s,"
                         f" success {bool(d.success)}")  # fmt: skip
        if f.maps:
            lines.append("  maps: " + ", ".join(f.maps))
        if f.timings:
            lines.append(
                "  timings [s]: " + ", ".join(f"{k} {v:.2f}" for k, v in f.timings.items())
            )
    return "\n".join(lines)


def design_summary(path, design_id: str) -> str:
    """A text description of one stored design."""
    with results_io.open(path, warn=False) as f:
        if design_id not in f.designs:
            raise StudyError(f"{path}: no design {design_id!r}; stored: {list(f.designs)}")
        d = f.designs[design_id]
        lines = [f"{design_id} of {f.study_name!r} ({d.status}): success {bool(d.success)}"]
        lines.append("  dimensions [m]: " + ", ".join(
            f"{n} = {v:.4f}" for n, v in zip(d.dimension_names, d.dims, strict=True)))  # fmt: skip
        lines.append("  gains: " + ", ".join(
            f"{n} = {v:.4g}" for n, v in zip(d.gain_names, d.gains, strict=True)))  # fmt: skip
        lines.append(f"  q = {np.round(d.q, 5).tolist()}")
        lines.append(f"  alpha {d.alpha:.4g}, beta {d.beta:.4g}, gamma {d.gamma:.4g},"
                     f" delta {d.delta:.4g}, margin {d.margin:.4g},"
                     f" certified {bool(d.certified)}")  # fmt: skip
        lines.append(f"  decay rate {d.decay_rate:.4g} 1/s; eigenvalues (max real part)"
                     f" {np.max(np.real(d.eigenvalues)):.4g}")  # fmt: skip
        c = d.contacts
        lines.append(f"  contacts: f_n {np.round(c.f_n, 4).tolist()} N, f_t"
                     f" {np.round(c.f_t, 4).tolist()} N,"
                     f" dn {np.round(c.dn * 1e3, 4).tolist()} mm")  # fmt: skip
        if d.simulation is not None:
            s = d.simulation
            lines.append(f"  simulation: {s.verdict}, rate {s.rate:.4g} 1/s"
                         f" (eigenvalues {s.predicted_rate:.4g} 1/s)")  # fmt: skip
    return "\n".join(lines)


def simulate_design(path, design_id: str, perturbation: float = 0.01) -> str:
    """Simulate a stored design nonlinearly from the file alone; a one-paragraph report."""
    from codesign.figures import design_point

    with results_io.open(path, warn=False) as f:
        if design_id not in f.designs:
            raise StudyError(f"{path}: no design {design_id!r}; stored: {list(f.designs)}")
        model, point, _shape = design_point(f, design_id)
    sim = Simulator(model).run(point, perturbation=perturbation)
    return (f"{design_id}: {sim.verdict}; fitted rate {sim.rate:.4g} 1/s"
            f" vs {sim.predicted_rate:.4g}"
            f" 1/s from the eigenvalues; {sim.t[-1]:.3g} s simulated in {sim.wall_time:.2f} s;"
            f" integrator: {sim.message}")  # fmt: skip


def plan_study(study) -> tuple[bool, str]:
    """Algorithm 6.2 for the study's gripper (its fixed dimensions) and first object.

    Dimensions with ``lower < upper`` in the study stay free (e.g. the gripper's
    base, placed by the robot); the others are the given gripper.
    """
    from codesign.planning import Planner, PlanOptions

    spec = synthesis_spec(study)
    solvers = solvers_for(spec)
    dims = [d.nominal if d.fixed else 0.5 * (d.lower + d.upper) for d in study.gripper.dimensions]
    free = tuple(study.gripper.free_dimensions)
    bounds = {d.name: (d.lower, d.upper) for d in study.gripper.dimensions if not d.fixed}
    options = PlanOptions(samples=study.search.samples, mode=study.search.mode,
                          preselect=study.search.preselect,
                          first_feasible=study.search.first_feasible,
                          multistart=study.search.multistart)  # fmt: skip
    planner = Planner(solvers.nlp, options)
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
