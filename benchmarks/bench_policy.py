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

``python -m benchmarks policy --reference`` instead compares the default policy with
the reference — one attempt of 3000 iterations, no screen, no stall rule, the
independent check (:meth:`codesign.nlp.SolvePolicy.single`) — pair by pair: on the
demo study at 12, 16, 24, 32 and 48 samples and on every other shipped synthesis
study at its test size. It prints the pairs each case loses (feasible under the
reference, not under the default) and gains, the iterations per pair reaching the
NLP of both, and exits 1 on any lost pair. The reference costs 260–2000 s per case
(800 s at 16 samples): its outcome is cached under ``benchmarks/.cache/`` keyed by
the package's source and the case, so a rerun on unchanged code only solves the
default.
"""

from __future__ import annotations

import hashlib
import os
import pickle
import sys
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
CACHE = Path(__file__).resolve().parent / ".cache"
REFERENCE = SolvePolicy.single(3000)

#: (label, study file, overrides): the demo at five sizes, the other synthesis studies
#: at their test size (tests/test_studies.py)
CASES = (
    *((f"demo, {n} samples", DEMO, {"search.samples": n}) for n in (12, 16, 24, 32)),
    ("fruit (test size)", ROOT / "studies" / "fruit_parallel_jaw.toml",
     {"search.samples": 12, "search.refine_per_object": 1}),
    ("coin (test size)", ROOT / "studies" / "fixture_coin_snapping.toml", {"search.samples": 16}),
    ("trapezoid (test size)", ROOT / "studies" / "two_finger_trapezoid.toml",
     {"search.samples": 24}),
    ("demo, 48 samples", DEMO, {"search.samples": 48}),
)  # fmt: skip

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


def _reference_spec(spec):
    spec = _with_ipopt(spec, max_iter=3000)
    return replace(spec, policy=REFERENCE, refine=False)


def _source_hash() -> str:
    """A hash of the package's source: a cached reference is valid for this code only."""
    h = hashlib.sha256()
    for path in sorted((ROOT / "codesign").rglob("*.py")):
        h.update(path.relative_to(ROOT).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def _feasible_pairs(result) -> dict:
    """``{object: (feasible (m, n_cells), iterations per pair reaching the NLP, pairs)}``."""
    out = {}
    for st in result.studies:
        reached = st.iterations > 0
        out[st.name] = (np.asarray(st.feasible), float(st.iterations[reached].sum()),
                        int(reached.sum()))  # fmt: skip
    return out


def _cached_reference(label, path, overrides, code: str, workers: int):
    key = hashlib.sha256(repr((code, label, path.read_bytes(), sorted(overrides.items())))
                         .encode()).hexdigest()[:20]  # fmt: skip
    file = CACHE / f"reference_{key}.pkl"
    if file.exists():
        with open(file, "rb") as f:
            return pickle.load(f), True
    spec = _reference_spec(synthesis_spec(study.load(path, overrides)))
    result, _ = _run(spec, workers)
    pairs = _feasible_pairs(result)
    CACHE.mkdir(exist_ok=True)
    with open(file, "wb") as f:
        pickle.dump(pairs, f)
    return pairs, False


def compare_with_reference(workers: int = 2) -> int:
    """Default policy against the reference, pair by pair, on every case; 1 if a pair is lost."""
    code, lost_any = _source_hash(), False
    print(f"default policy against the reference (one attempt of 3000 iterations, no screen, "
          f"no stall rule), {workers} worker processes (load average "
          f"{os.getloadavg()[0]:.1f})")  # fmt: skip
    print(f"  {'case':24s} {'object':10s} {'reference':>9s} {'default':>8s} {'lost':>5s} "
          f"{'gained':>6s} {'ref it/pair':>11s} {'it/pair':>8s}")  # fmt: skip
    for label, path, overrides in CASES:
        ref, cached = _cached_reference(label, path, overrides, code, workers)
        spec = replace(synthesis_spec(study.load(path, overrides)), refine=False)
        default = _feasible_pairs(_run(spec, workers)[0])
        for name, (want, ref_iter, ref_n) in ref.items():
            got, it, n = default[name]
            lost = np.argwhere(want & ~got)
            gained = np.argwhere(got & ~want)
            lost_any |= bool(lost.size)
            print(f"  {label:24s} {name[:10]:10s} {int(want.sum()):9d} {int(got.sum()):8d} "
                  f"{len(lost):5d} {len(gained):6d} {ref_iter / max(ref_n, 1):11.1f} "
                  f"{it / max(n, 1):8.1f}{'  (cached reference)' if cached else ''}")  # fmt: skip
            for kind, rows in (("lost", lost), ("gained", gained)):
                if rows.size:
                    pairs = ", ".join(f"({j}, {c})" for j, c in rows.tolist())
                    print(f"  {'':24s} {kind} (combination, cell): {pairs}")
    print("no pair lost" if not lost_any else "LOST PAIRS: the default policy misses what the "
          "reference finds")  # fmt: skip
    return 1 if lost_any else 0


def main(argv: list[str] | None = None) -> int:
    """Compare the policies on the demo study, then time it against its size.

    With ``--reference`` (on the command line or in ``argv``): only the pair-by-pair
    comparison with the reference (:func:`compare_with_reference`).
    """
    args = sys.argv[1:] if argv is None else argv
    if "--reference" in args:
        return compare_with_reference()
    _timing()
    return 0


def _timing() -> None:
    """Compare the policies on the demo study, then time it against its size."""
    base = synthesis_spec(study.load(DEMO))
    variants = {"old: 3 x 300, all retried": replace(_with_ipopt(base, max_iter=300), policy=OLD),
                "default": base, "default, tol 1e-6": _with_ipopt(base, tol=1e-6)}  # fmt: skip
    runs = {label: _run(spec) for label, spec in variants.items()}
    # "same set" and "same design" against the default itself: a timing table only
    # (the independent check is --reference)
    ref_st, ref = runs["default"][0].studies[0], runs["default"][0].refined
    print(f"{DEMO.name}: {base.samples} samples, {base.n_cells} cells, serial "
          f"(load average {os.getloadavg()[0]:.1f})")  # fmt: skip
    print(f"  {'policy':28s} {'NLP s':>7s} {'total s':>8s} {'pairs':>6s} {'iter/pair':>9s} "
          f"{'feasible/cell':>14s} {'= default':>9s} {'= design':>8s}")  # fmt: skip
    for label, (result, wall) in runs.items():
        st, n, statuses = _summary(result)
        same_set = np.array_equal(st.feasible, ref_st.feasible)
        same_design = result.refined is not None and ref is not None
        same_design = same_design and np.allclose(result.refined.dims, ref.dims, atol=1e-9)
        print(f"  {label:28s} {result.timings.nlp:7.1f} {wall:8.1f} {n:6d} "
              f"{st.iterations.sum() / max(n, 1):9.1f} {st.feasible.sum(0).tolist()!s:>14s} "
              f"{same_set!s:>9s} {same_design!s:>8s}")  # fmt: skip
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
