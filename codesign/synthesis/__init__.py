"""Algorithm 6.1 — gripper and controller synthesis over a grid of dimension cells.

docs/theory/codesign.rst (the whole-arm paper §6). For every object (scenario) the boundary is
sampled, the k-combinations of contact samples are enumerated (optionally pre-selected,
Riedel et al., 2010), the contact forces of each combination are distributed
(``min Σ|F_i|²``, :mod:`codesign.forces`; :func:`prepare`), and the co-design NLP
(:mod:`codesign.nlp`) is solved for every (combination, dimension cell) of the
grid. Cells are the Cartesian product of per-dimension intervals; each solve
gets its cell as dimension bounds. The feasibility/margin matrix is then
*intersected* (:func:`intersect`): cells feasible for every object come first,
ranked by the fewest feasible combinations of any object, then the total, then
the worst object's best margin (for one object: most feasible combinations,
ties by margin). The winner is *refined* (:func:`refine`) by a multi-scenario
NLP with shared dimensions (and, optionally, gains), per-scenario joints, gains
and forces, maximising the worst-case margin; every scenario of the refined
design is re-verified from the model (:func:`codesign.nlp.verify`: equilibrium,
limits, eigenvalues, criterion) and by the nonlinear simulation
(:class:`codesign.stability.Simulator`).

Conventions
-----------
- Combinations are **ordered**: row ``(i, j)`` puts sample ``i`` under pad 1 and
  ``j`` under pad 2. For topologies whose pads are not interchangeable both
  orders are distinct grasps; ``ordered=False`` enumerates each set once.
- Boundary coverage of a cell is the fraction of the ``N`` boundary samples that
  appear in at least one feasible combination of the cell. Samples are uniform
  in arc length, so it is the covered fraction of the perimeter to within one
  sample spacing (each sample stands for ``perimeter / N``).
- Work units are chunks of combinations × all cells; :func:`solve_unit` is pure
  and results do not depend on the chunking (warm starts only pass from one
  cell to the next of the *same* combination). A worker gets its NLP from
  :func:`solvers_for`, the executors' per-process cache
  (:func:`codesign.parallel.process_state`) keyed by the spec's content, so it
  builds it once, not per task.
- Each solve starts from a pad placement found by the batched projected
  Levenberg–Marquardt search of :class:`codesign.scenario.ReachSolver` (joints,
  dimensions in the cell and penetrations between the ``f_min`` and ``f_max``
  ones, from a grid of joint starts; the reach search itself starts at the cell
  centre). A (combination, cell) it cannot reach within ``reach_tol`` is recorded
  as ``Unreachable`` without an NLP solve; the others follow the spec's
  :class:`codesign.nlp.SolvePolicy`: per attempt (the next-best placement) the
  geometry screen (the NLP without its stability constraints, a relaxation that
  gives up on infeasible pairs in ~25 iterations), then the full NLP within the
  attempt's iterations (going on while still promising, up to ``extend_to``),
  stopped early when its constraint violation stalls; only the statuses the policy
  names (out of iterations, stalled) earn another attempt
  (:func:`codesign.nlp.solve_with_policy`). Against one attempt of 3000 iterations
  (``python -m benchmarks policy --reference``) the demo study at 12–32 samples
  at 12–48 samples loses no feasible pair (a screen rejection near feasible is
  decided by a short full solve), for 14–19x fewer IPOPT iterations (56 and 69
  per pair at 16 and 48 samples, against 1044 and 966).
- The refinement is the optimum of a lexicographic objective (:func:`refine`,
  :data:`REFINE_OBJECTIVE`): the worst-case margin up to 0.999,
  then the least squeeze and a tie-break toward the nominal dimensions and
  mid-range gains.
- Statuses in the matrix: IPOPT's return status, ``Stalled``,
  ``Screen_Infeasible``, ``Verification_Failed``, ``Unreachable``, or for
  combinations that never reached the NLP ``Preselect_Rejected`` /
  ``Force_Infeasible`` (the reason is in ``message``).

Import convention::

    import codesign as cds
    spec = cds.synthesis.SynthesisSpec(topology, law, scenarios, f_min=1.0, f_max=50.0, ...)
    result = cds.synthesis.run_synthesis(spec)
"""

from __future__ import annotations

from codesign.synthesis._cells import (
    Intersection,
    UnitOutput,
    build_solvers,
    intersect,
    run_unit,
    solve_unit,
    solvers_for,
    unit_task,
)
from codesign.synthesis._designs import DesignOutput, MapUnit, SimulationUnit, design_unit
from codesign.synthesis._driver import (
    ScenarioStudy,
    SynthesisResult,
    SynthesisTimings,
    prepare,
    run_synthesis,
)
from codesign.synthesis._record import DesignRecord, design_record
from codesign.synthesis._refine import OBJECTIVE as REFINE_OBJECTIVE
from codesign.synthesis._refine import RefinedDesign, RefinedScenario
from codesign.synthesis._serve import refine
from codesign.synthesis._spec import CellRecord, SynthesisSpec, SynthesisUnit

__all__ = [
    "REFINE_OBJECTIVE",
    "CellRecord",
    "DesignOutput",
    "DesignRecord",
    "Intersection",
    "MapUnit",
    "RefinedDesign",
    "RefinedScenario",
    "ScenarioStudy",
    "SimulationUnit",
    "SynthesisResult",
    "SynthesisSpec",
    "SynthesisTimings",
    "SynthesisUnit",
    "UnitOutput",
    "build_solvers",
    "design_record",
    "design_unit",
    "intersect",
    "prepare",
    "refine",
    "run_synthesis",
    "run_unit",
    "solve_unit",
    "solvers_for",
    "unit_task",
]
