"""Benchmark of a run's tail: the refinement and the designs stage, serial vs a 2-process pool.

Run with ``python -m benchmarks tail``. The demo study's NLP stage runs once (on
a 2-process pool, minutes); then its tail — :func:`codesign.synthesis.refine` of
the best cell and the designs stage (:func:`codesign.synthesis.design_unit`: each design's
simulation and gain maps) — runs ``REPEATS`` times on ``workers=1`` and on a
warm ``workers=2`` pool (its workers hold the study's solvers, as after the NLP
stage), alternating, side by side. Prints the wall times, the best of each and
their ratio, and checks that both give the same refinement (iterations, worst
margin). Measures and checks; asserts nothing.

Import convention::

    import codesign as cds
"""

from __future__ import annotations

import itertools
import os
import time
from dataclasses import replace

import codesign as cds
from codesign._runtime import selftest as _selftest
from codesign.app.compose import synthesis_spec
from codesign.app.maps import search_bounds
from codesign.parallel import make_executor
from codesign.synthesis import (
    MapUnit,
    SimulationUnit,
    build_solvers,
    design_unit,
    refine,
    run_synthesis,
    solvers_for,
)

__all__ = ["main"]

DEMO_STUDY = "studies/whole_arm_ellipse.toml"
REPEATS = 2


def _tail(executor, spec, study, studies, cell):
    """(refine [s], designs stage [s], number of design units, the refined design)."""
    model = solvers_for(spec).model
    start = time.perf_counter()
    refined = refine(spec, studies, cell, executor=executor, on_log=lambda _text: None)
    mid = time.perf_counter()
    cases = [c for c in refined.scenarios if c.success]
    maps = study.maps
    units = [SimulationUnit(c.verification.point) for c in cases]
    grid = list(itertools.product(maps.sections, maps.frames))
    units += [MapUnit(c.point, tuple(axes), frame, maps.resolution, maps.span,
                      search_bounds(model, study, axes))
              for c in cases for axes, frame in grid]  # fmt: skip
    executor.map_units(design_unit, units, setup=build_solvers, setup_args=(spec,))
    return mid - start, time.perf_counter() - mid, len(units), refined


def main() -> None:
    """Time the demo's tail serially and on a warm 2-process pool; print the comparison."""
    study = cds.study.load(DEMO_STUDY)
    spec = synthesis_spec(study)
    print(f"demo study {DEMO_STUDY}: NLP stage once, then its tail {REPEATS}x per executor; "
          f"load average {os.getloadavg()[0]:.2f}")  # fmt: skip
    with make_executor(workers=2) as executor:
        result = run_synthesis(replace(spec, refine=False), executor=executor,
                               on_log=lambda _text: None)  # fmt: skip
    studies, cell = result.studies, result.best_cell
    if cell < 0:
        print(f"no best cell ({result.message}): nothing to refine")
        return
    rows: dict[int, list] = {1: [], 2: []}
    for _ in range(REPEATS):
        for workers in (1, 2):
            with make_executor(workers=workers) as executor:
                # warm, as after the NLP stage: every worker holds the study's solvers
                executor.map_units(_selftest.sleep, [0.3] * workers, setup=build_solvers,
                                   setup_args=(spec,))  # fmt: skip
                rows[workers].append(_tail(executor, spec, study, studies, cell))
            t_ref, t_des, n_units, refined = rows[workers][-1]
            print(f"workers={workers}: refine {t_ref:6.2f} s, designs stage {t_des:6.2f} s "
                  f"({n_units} units), tail {t_ref + t_des:6.2f} s; refinement "
                  f"{refined.iterations} iterations, worst margin {refined.worst_margin:.10f}; "
                  f"load {os.getloadavg()[0]:.2f}")  # fmt: skip
    best = {w: min(r[0] + r[1] for r in rows[w]) for w in rows}
    first = rows[1][0][3]
    same = all(r[3].iterations == first.iterations and r[3].worst_margin == first.worst_margin
               for w in rows for r in rows[w])  # fmt: skip
    print(f"best tail: {best[1]:.2f} s serial, {best[2]:.2f} s on 2 workers "
          f"(speed-up {best[1] / best[2]:.2f}); same refinement: {same}")  # fmt: skip
    print(f"load average {os.getloadavg()[0]:.2f} after the run")


if __name__ == "__main__":
    main()
