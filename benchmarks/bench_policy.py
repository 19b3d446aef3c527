"""Attempt policy: IPOPT iterations, statuses and time per pair, and study time against size.

``python -m benchmarks policy``. On ``make demo``'s study (Algorithm 6.1, serial,
side by side in one process):

1. policies: the old one (three attempts of 300 iterations, every failure retried,
   no screen), the default (:class:`codesign.nlp.SolvePolicy`: screen, attempts of
   200 and 100, retry only after running out of iterations or stalling) and the
   default with IPOPT ``tol`` 1e-6; per policy the wall time of the NLP stage, the
   IPOPT iterations per pair that reaches the NLP (all attempts, screen included),
   the final statuses' shares, the feasible pairs per cell, and whether the
   feasible set and the refined design equal the default's;
2. study time against boundary samples (12, 24, 36, 48) and dimension cells
   (1, 2, 4) with the default policy on 2 worker processes.

``CODESIGN_BENCH_REFERENCE=1`` adds the reference policy (one attempt of 3000
iterations, no screen, no stall rule; about 1000 s at 16 samples).
"""

from __future__ import annotations

import os
import time
from collections import Counter
from dataclasses import replace
from pathlib import Path

import numpy as np

from codesign import study
from codesign.app.compose import synthesis_spec
from codesign.nlp import SolvePolicy
from codesign.parallel import make_executor
from codesign.synthesis import run_synthesis

ROOT = Path(__file__).resolve().parents[1]
DEMO = ROOT / "studies" / "whole_arm_ellipse.toml"

OLD = SolvePolicy(max_iter=(300, 300, 300), screen=False, stall_window=0,
                  retry_on=("Maximum_Iterations_Exceeded", "Infeasible_Problem_Detected",
                            "Restoration_Failed", "Verification_Failed",
                            "Search_Direction_Becomes_Too_Small"))  # fmt: skip


def _with_ipopt(spec, **options):
    ipopt = {**dict(spec.options.ipopt), **options}
    return replace(spec, options=replace(spec.options, ipopt=tuple(ipopt.items())))


def _run(spec, workers=1):
    with make_executor(workers) as executor:
        start = time.perf_counter()
        result = run_synthesis(spec, executor=executor)
        return result, time.perf_counter() - start


def _summary(result):
    st = result.studies[0]
    reached = st.iterations > 0
    statuses = Counter(np.asarray(st.status)[reached].tolist())
    n = int(reached.sum())
    return st, n, statuses


def main() -> None:
    """Compare the policies on the demo study, then time it against its size."""
    base = synthesis_spec(study.load(DEMO))
    variants = {"old: 3 x 300, all retried": replace(_with_ipopt(base, max_iter=300), policy=OLD),
                "default": base, "default, tol 1e-6": _with_ipopt(base, tol=1e-6)}  # fmt: skip
    if os.environ.get("CODESIGN_BENCH_REFERENCE"):
        variants["reference: 1 x 3000"] = replace(_with_ipopt(base, max_iter=3000),
                                                  policy=SolvePolicy.single(3000))  # fmt: skip
    runs = {label: _run(spec) for label, spec in variants.items()}
    ref_st, ref = runs["default"][0].studies[0], runs["default"][0].refined
    print(f"{DEMO.name}: {base.samples} samples, {base.n_cells} cells, serial "
          f"(load average {os.getloadavg()[0]:.1f})")  # fmt: skip
    print(f"  {'policy':28s} {'NLP s':>7s} {'total s':>8s} {'pairs':>6s} {'iter/pair':>9s} "
          f"{'feasible/cell':>14s} {'same set':>8s} {'same design':>11s}")  # fmt: skip
    for label, (result, wall) in runs.items():
        st, n, statuses = _summary(result)
        same_set = np.array_equal(st.feasible, ref_st.feasible)
        same_design = result.refined is not None and ref is not None
        same_design = same_design and np.allclose(result.refined.dims, ref.dims, atol=1e-9)
        print(f"  {label:28s} {result.timings.nlp:7.1f} {wall:8.1f} {n:6d} "
              f"{st.iterations.sum() / max(n, 1):9.1f} {st.feasible.sum(0).tolist()!s:>14s} "
              f"{same_set!s:>8s} {same_design!s:>11s}")  # fmt: skip
        shares = ", ".join(f"{k} {v / n:.0%}" for k, v in statuses.most_common())
        print(f"  {'':28s} final statuses: {shares}")
    ratio = runs["old: 3 x 300, all retried"][0].timings.nlp / runs["default"][0].timings.nlp
    print(f"  time ratio old / default (NLP stage): {ratio:.1f}")
    print("\nstudy time against size (default policy, 2 worker processes)")
    print(f"  {'samples':>7s} {'cells':>5s} {'pairs':>6s} {'feasible':>8s} {'NLP s':>7s} "
          f"{'refine s':>8s} {'total s':>8s}")  # fmt: skip
    link = base.topology.dimension_index("link1_length")
    for samples, cells in ((12, 2), (24, 2), (36, 2), (48, 2), (24, 1), (24, 4)):
        grid = list(base.cells)
        grid[link] = cells
        result, wall = _run(replace(base, samples=samples, cells=tuple(grid)), workers=2)
        st, n, _ = _summary(result)
        print(
            f"  {samples:7d} {cells:5d} {n:6d} {int(st.feasible.sum()):8d} "
            f"{result.timings.nlp:7.1f} {result.timings.refine:8.1f} {wall:8.1f}"
        )


if __name__ == "__main__":
    main()
