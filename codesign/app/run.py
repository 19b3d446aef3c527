"""The study runner: a study file in, a self-describing HDF5 results file out.

This is what ``codesign run`` does (DESIGN.md "Study files", "Results", "Scale"):

1. compose the study into a :class:`~codesign.synthesis.SynthesisSpec`
   (:func:`codesign.app.compose.synthesis_spec`, the one composition);
2. run Algorithm 6.1 (:func:`codesign.synthesis.run_synthesis`) with its work
   units on an executor of :mod:`codesign.parallel` (local processes or Dask),
   writing every finished unit to the results file at once, so a killed run loses
   at most the units in flight; ``resume=True`` reads the finished units back from
   the file and runs only the rest, which ends with the same results as an
   uninterrupted run (units are deterministic and stored in canonical order);
3. store the refined designs (each with its solution record from the refinement
   and its nonlinear simulation), the study's gain-space maps through each
   design, and the timings, then mark the file complete — only then. The
   simulations and the maps are work units on the same executor
   (:func:`codesign.synthesis.design_unit`), stored in canonical order, and the refinement
   tries its further combinations on it too, so a pool stays busy after the NLP
   stage and the file is the same whatever the executor.

Progress is reported in stages, each counted once: ``solve`` ((combination,
cell) pairs), ``refine``, ``simulate`` and ``maps`` (designs and maps done).

**Signals.** While a run is in progress (in the main thread), SIGINT and SIGTERM
do not kill it (:mod:`codesign._runtime.signals`; the ``codesign`` command line installs
the handlers at its start, so a signal while the study loads stops it too,
before the file is touched; called from Python, :func:`run_study` installs them
for the run): the first one asks it to stop at once — serially inside the
IPOPT solve in progress (the co-design NLPs' iteration callback polls the
request and ends the solve; the unit so stopped is not stored and is redone on
resume), on a process pool by dropping the units in flight (their workers are
killed) — then the file is committed with
status ``interrupted`` (resumable) and :class:`~codesign.errors.RunInterrupted`
is raised (the CLI exits 128 + signal with one line). A second signal stops the
process at once; the file is then resumable as after a kill.

Import convention::

    import codesign as cds
    outcome = cds.app.run_study(cds.study.load("studies/whole_arm_ellipse.toml"))
"""

from __future__ import annotations

import contextlib
import functools
import itertools
import time
import tomllib
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from codesign import results as results_io
from codesign._runtime.capture import captured
from codesign._runtime.signals import stopping
from codesign.app.compose import synthesis_spec
from codesign.app.maps import MAP_SUFFIX, search_bounds
from codesign.app.stored import topology_record
from codesign.app.terminal import CasadiWarning, casadi_warnings
from codesign.errors import RunInterrupted, StudyError
from codesign.nlp import CodesignResult
from codesign.parallel import make_executor
from codesign.results import FeasibilityRow
from codesign.synthesis import (
    CellRecord,
    DesignOutput,
    MapUnit,
    SimulationUnit,
    build_solvers,
    design_record,
    design_unit,
    prepare,
    run_synthesis,
    solvers_for,
)

__all__ = ["RunOutcome", "run_study"]

Progress = Callable[[str, int, int], None]
"""``progress(stage, done, total)``, stages ``solve``, ``refine``, ``simulate``, ``maps``."""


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
        Work units of the run (the batches of pairs a worker solves and the file stores
        at once); ``n_resumed`` of them were read back from the file.
    n_resumed : int
    wall_time : float
        Seconds [s].
    n_pairs : int
        (combination, dimension cell) pairs that reached the NLP stage (one co-design
        NLP each), as the progress bar counts them.
    """

    path: Path
    success: bool
    message: str
    designs: tuple
    n_units: int
    n_resumed: int
    wall_time: float
    n_pairs: int = 0


def run_study(
    study,
    *,
    workers: int | None = None,
    scheduler=None,
    resume: bool = False,
    progress: Progress | None = None,
    output: Path | None = None,
    force_resume: bool = False,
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
        ``progress(stage, done, total)`` (see :data:`Progress`).
    output : Path, optional
        Results file; default the study's ``[output] path``.
    force_resume : bool
        Resume even if the study's TOML differs from the one the file was written
        with (the file records it in its ``forced_resume`` attribute).

    Raises
    ------
    StudyError
        If the results file exists and ``resume`` is not set, or ``resume`` finds
        that the study changed (the message names the keys) without ``force_resume``.
    codesign.errors.RunInterrupted
        SIGINT or SIGTERM stopped the run (see the module notes); the file's
        status is ``interrupted`` and ``resume=True`` continues it.
    codesign.errors.ResultsError
        Another run is writing the same results file.
    """
    path = Path(output if output is not None else study.output.path)
    untouched = f"{path} is unchanged" if path.exists() else "nothing was written"
    with stopping("run", untouched) as stop:
        stop.check()  # a signal since the command line started: nothing is touched
        return _run(study, path, workers, scheduler, resume, progress, force_resume, stop)


def _run(study, path, workers, scheduler, resume, progress, force_resume, stop) -> RunOutcome:
    start = time.perf_counter()

    def report(stage: str, done: int, total: int) -> None:  # every report is a safe point
        stop.check()
        if progress is not None:
            progress(stage, done, total)

    # an empty file is what a creation killed half-way leaves where hard links are missing
    started = path.exists() and path.stat().st_size > 0
    note = ""
    if started and not resume:
        raise StudyError(f"{path}: results file exists; use --resume to continue it "
                         "or remove it to start again")  # fmt: skip
    if resume and started:
        with results_io.open(path, warn=False) as done_file:
            changed = _changed_keys(done_file.study_toml, study)
            record = topology_record(study)
            if record is not None and done_file.topology_source not in (None, record[1]):
                changed.append(f"the source of the topology module {record[0]}")
            if changed and not force_resume:
                raise StudyError(
                    f"{path}: the study changed since this file was written ({', '.join(changed)});"
                    " --resume would mix two studies: remove the file to start again, or pass "
                    "--force-resume to continue it anyway (recorded in the file)"
                )
            complete, designs = done_file.complete, tuple(done_file.designs)
        if complete:  # a journal a kill left after the last commit is stale: tidied away
            results_io.remove_stale_journal(path)
            return RunOutcome(path, bool(designs), "already complete", designs, 0, 0, 0.0)
        open_writer = functools.partial(results_io.ResultsWriter.resume, path)
        if changed:
            note = f"resumed with a changed study: {', '.join(changed)}"
    else:
        path.parent.mkdir(parents=True, exist_ok=True)
        open_writer = functools.partial(results_io.ResultsWriter, path, study.source_text,
                                        study.name, topology=topology_record(study))  # fmt: skip
    spec = synthesis_spec(study)
    counts = {"units": 0, "resumed": 0}
    with make_executor(workers, scheduler) as executor:
        executor.stop_check = stop.check
        # the solvers first, then the workers: forked workers inherit them (codesign.parallel)
        solvers_for(spec)
        executor.start()
        try:
            writer = open_writer()  # after the workers started: they never hold its lock
        except FileExistsError:  # another run created the file since the check above
            raise StudyError(
                f"{path}: another run created this results file as this one started; use "
                "--resume to continue it (once that run stopped) or remove it to start again"
            ) from None
        stop.hint = f"{path} is resumable with --resume"

        def stored(unit) -> list[CellRecord] | None:
            counts["units"] += 1
            table = writer.stored_rows(unit.scenario, unit.combination_ids)
            if table is None:
                return None
            counts["resumed"] += 1
            return [CellRecord(**row) for row in table]

        with writer:
            if note:
                writer.note("forced_resume", note)
            with _captured(writer):
                _declare(writer, spec)
                try:
                    result = run_synthesis(spec, progress=report, executor=executor,
                                           stored=stored, on_unit=writer.append_feasibility,
                                           on_log=_logged(writer.append_log))  # fmt: skip
                    _write_rejected(writer, result)
                    designs, t_sim, t_maps = _write_designs(writer, spec, study, result, report,
                                                            executor)  # fmt: skip
                except RunInterrupted:  # a solver stopped on the request: say how to resume
                    stop.check()
                    raise
            writer.write_timings(
                build=result.timings.build, force_stage=result.timings.force_stage,
                nlp=result.timings.nlp, refine=result.timings.refine, simulate=t_sim,
                maps=t_maps, total=time.perf_counter() - start,
            )  # fmt: skip
            writer.complete()
    return RunOutcome(path, bool(result.success and designs), result.message, designs,
                      counts["units"], counts["resumed"], time.perf_counter() - start,
                      result.n_solves)  # fmt: skip


@contextlib.contextmanager
def _captured(writer):
    """Send what the solvers print in this process to the results file's ``/log``.

    CasADi's warnings in it are also issued as :class:`~codesign.app.terminal.CasadiWarning`
    (the CLI shows each once, in one line).
    """
    out = None
    try:
        with captured() as out:
            yield
    finally:
        if out is not None and out.text:
            _logged(writer.append_log)(out.text)


def _logged(append_log):
    """``append_log`` that also re-issues the CasADi warnings of the text it stores."""

    def append(text: str):
        for message in casadi_warnings(text):
            warnings.warn(f"CasADi: {message}", CasadiWarning, stacklevel=2)
        return append_log(text)

    return append


def _changed_keys(stored: str, current) -> list[str]:
    """Dotted keys whose values differ between the stored and the current effective study.

    Both sides are compared in canonical form (:func:`codesign.study.canonical`,
    :func:`codesign.study.dumps`): a file with ``--set`` overrides is the same study as
    a file already holding those values, and defaults written out equal defaults left
    out. A stored text that no longer loads is compared as written.
    """
    from codesign import study as study_mod

    try:
        stored = study_mod.canonical(stored, current.path)
    except (StudyError, OSError):
        pass
    current = study_mod.dumps(current)

    def flat(text: str) -> dict:
        try:
            data = tomllib.loads(text or "")
        except tomllib.TOMLDecodeError:
            return {"<unparsable study TOML>": text}
        out = {}

        def walk(node, prefix):
            if isinstance(node, dict):
                for k, v in node.items():
                    walk(v, f"{prefix}{k}.")
            else:
                out[prefix.rstrip(".")] = node

        walk(data, "")
        return out

    a, b = flat(stored), flat(current)
    return sorted(k for k in a.keys() | b.keys() if a.get(k) != b.get(k))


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


def _write_designs(writer, spec, study, result, progress,
                   executor) -> tuple[tuple[str, ...], float, float]:  # fmt: skip
    """Store the refined design per scenario, its simulation and its gain maps.

    The simulations and the maps are work units on ``executor``
    (:func:`codesign.synthesis.design_unit`), all submitted at once — simulations first —
    so that they run in parallel on a pool; their outputs are stored in
    canonical order (every design, then ``/refinement``, then the maps design
    by design, section by section, frame by frame) as soon as all before them
    are, so the file is the same whatever the executor.

    Returns the design ids and the wall times [s] until the last design was
    stored (the simulations) and from then until the last map was.
    """
    refined = result.refined
    if refined is None or not refined.scenarios:
        return (), 0.0, 0.0
    model = solvers_for(spec).model
    # only verified scenarios become designs; /refinement records every one and why
    cases = [(i, case) for i, case in enumerate(refined.scenarios) if case.success]
    ids = [f"design{n}" for n in range(len(cases))]
    grid = list(itertools.product(study.maps.sections, study.maps.frames))
    maps = [(design_id, axes, frame, MapUnit(case.point, tuple(axes), frame,
                                             study.maps.resolution, study.maps.span,
                                             search_bounds(model, study, axes)))
            for design_id, (_, case) in zip(ids, cases, strict=True)
            for axes, frame in grid]  # fmt: skip
    units = [SimulationUnit(case.verification.point) for _, case in cases]
    units += [m[-1] for m in maps]
    outputs: list = [None] * len(units)
    start, marks = time.perf_counter(), [0]

    def store(n: int, out: DesignOutput) -> None:
        if out.log:
            writer.append_log(out.log)
        if n < len(cases):
            case = cases[n][1]
            record = case.verification
            message = record.message
            if out.error:  # recorded, not fatal
                message = f"{message} simulation failed: {out.error}".strip()
            design = CodesignResult(  # objective: the total force Σ|F_i|² [N²]
                success=record.ok, status="Refined", message=message,
                iterations=refined.iterations, solve_time=refined.solve_time,
                objective=record.total_force, verification=record,
            )  # fmt: skip
            writer.write_design(ids[n], design, model, out.value, scenario=case.scenario,
                                combination=case.combination, cell=refined.cell,
                                objective_units="N^2",
                                record=design_record(design, model))  # fmt: skip
        else:
            design_id, axes, frame, _ = maps[n - len(cases)]
            name = f"{design_id}_{axes[0]}_{axes[1]}{MAP_SUFFIX[frame]}"
            writer.write_map(name, out.value, design=design_id)
        if n == len(cases) - 1:
            writer.write_refinement(refined, {i: ids[k] for k, (i, _) in enumerate(cases)})
            marks.append(time.perf_counter() - start)
        if progress is not None:
            if n < len(cases):
                progress("simulate", n + 1, len(cases))
            else:
                progress("maps", n + 1 - len(cases), len(maps))

    done = [0]

    def finished(index: int, out: DesignOutput) -> None:
        outputs[index] = out
        while done[0] < len(units) and outputs[done[0]] is not None:
            store(done[0], outputs[done[0]])
            outputs[done[0]] = True  # stored; drop the output
            done[0] += 1

    if not cases:
        writer.write_refinement(refined, {})
    if progress is not None:
        progress("simulate", 0, len(cases))
    executor.map_units(design_unit, units, setup=build_solvers, setup_args=(spec,),
                       on_result=finished)  # fmt: skip
    t_sim = marks[-1]
    return tuple(ids), t_sim, time.perf_counter() - start - t_sim
