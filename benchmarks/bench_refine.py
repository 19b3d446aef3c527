"""The refined design from several feasible starts: ``python -m benchmarks refine``.

On ``make demo``'s study (Algorithm 6.1, serial): the cell stage once, then the
refinement from the run's own start and from the feasible solutions of four other
objectives of the per-pair NLP (``min_size``, ``min_torque``, ``min_gains``,
``max_margin``: other dimensions, gains and squeeze for the same combinations).
Only the rows the refinement starts from are re-solved (each object's best-margin
combinations of the cell, ``tests/harness.py``'s ``restarted``); a row whose solve
fails keeps its own, and ``rows`` counts those that changed (0: that objective
gives no other start, and its row proves nothing). Each row prints the refined
dimensions, gains and objective terms, the largest relative difference of the
dimensions from the first row and of the gains (over their bounds), and the
refinement's time. The claim checked: one design, dimensions to 1e-5 relative and
gains to 1e-4 of their bounds, whatever the start.
"""

from __future__ import annotations

import os
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from benchmarks._harness import harness
from codesign import study
from codesign.app.compose import synthesis_spec
from codesign.synthesis import refine, run_synthesis

ROOT = Path(__file__).resolve().parents[1]
DEMO = ROOT / "studies" / "whole_arm_ellipse.toml"


restarted = harness().restarted
OBJECTIVES = ("min_size", "min_torque", "min_gains", "max_margin")


def main(samples: int | None = None) -> int:
    """Refine the demo study from five starts; 1 if the designs differ beyond tolerance."""
    overrides = {} if samples is None else {"search.samples": samples}
    spec = synthesis_spec(study.load(DEMO, overrides))
    result = run_synthesis(replace(spec, refine=False))
    print(f"{DEMO.name}: {spec.samples} samples, cell {result.best_cell}, serial "
          f"(load average {os.getloadavg()[0]:.1f})")  # fmt: skip
    scale = np.maximum(np.abs(spec.gain_lower), np.abs(spec.gain_upper))
    names = spec.topology.dimension_names
    print(f"  {'start':14s} {'rows':>5s} {'method':34s} {'dims [m]':44s} {'gains':38s} "
          f"{'d dims':>8s} {'d gains':>8s} {'s':>5s}")  # fmt: skip
    first, worst = None, (0.0, 0.0)
    starts = [("the run's", result.studies, 0)]
    starts += [(name, *restarted(result, name)) for name in OBJECTIVES]
    for label, tables, changed in starts:
        t = time.perf_counter()
        r = refine(spec, tables, result.best_cell, simulate=False, on_log=lambda _text: None)
        elapsed = time.perf_counter() - t
        gains = r.scenarios[0].gains if r.scenarios else np.full(len(scale), np.nan)
        if first is None:
            first = (r.dims, gains)
        dd = float(np.max(np.abs(r.dims - first[0]) / np.maximum(np.abs(first[0]), 1e-9)))
        dg = float(np.max(np.abs(gains - first[1]) / scale))
        worst = (max(worst[0], dd), max(worst[1], dg))
        free = [i for i, n in enumerate(names) if spec.dims_lower[i] < spec.dims_upper[i]]
        dims = " ".join(f"{r.dims[i]:.6f}" for i in free)
        print(
            f"  {label:14s} {changed:5d} {r.method[:34]:34s} {dims:44s} "
            f"{' '.join(f'{g:.5g}' for g in gains):38s} {dd:8.1e} {dg:8.1e} {elapsed:5.1f}"
        )
    print(f"  objective: {r.objective}")
    print(f"  decided by: {'; '.join(r.active)}")
    ok = worst[0] <= 1e-5 and worst[1] <= 1e-4
    print(f"  largest differences: dims {worst[0]:.1e} (relative), gains {worst[1]:.1e} "
          f"(of their bounds): {'one design' if ok else 'DESIGNS DIFFER'}")  # fmt: skip
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
